#include "augment/symmetry.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <limits>
#include <string>

#include "solvers/geometry.h"
#include "solvers/projection.h"
#include "solvers/rotation.h"

namespace glass {

namespace {

// For each row of Q, the index of its nearest row of P (brute force, blocks of queries through
// one matrix product each) and, if asked, the distance.
std::vector<int> NearestRows(const MatrixX3d& Q, const MatrixX3d& P,
                             std::vector<double>* distance = nullptr) {
  constexpr Eigen::Index kBlock = 256;
  const Eigen::RowVectorXd pn = P.rowwise().squaredNorm().transpose();
  std::vector<int> nearest(Q.rows());
  if (distance) distance->resize(Q.rows());
  for (Eigen::Index s = 0; s < Q.rows(); s += kBlock) {
    const Eigen::Index m = std::min(kBlock, Q.rows() - s);
    // ‖q − p‖² − ‖q‖² = ‖p‖² − 2 q·p: the argmin needs no ‖q‖².
    const Eigen::MatrixXd D = (-2.0 * Q.middleRows(s, m) * P.transpose()).rowwise() + pn;
    for (Eigen::Index k = 0; k < m; ++k) {
      Eigen::Index j = 0;
      const double d = D.row(k).minCoeff(&j);
      nearest[s + k] = static_cast<int>(j);
      if (distance) (*distance)[s + k] = std::sqrt(std::max(0.0, d + Q.row(s + k).squaredNorm()));
    }
  }
  return nearest;
}

// The orthogonal S with det −1 minimising Σ_k ‖t_k − S x_k‖² (rows of T and X): S = Q·J with J a
// reflection and Q the best rotation onto the reflected X (OptimalRotation).
Eigen::Matrix3d OptimalReflection(const MatrixX3d& T, const MatrixX3d& X) {
  const Eigen::Matrix3d J = Eigen::Vector3d(1, 1, -1).asDiagonal();
  return OptimalRotation(T.transpose() * (X * J)) * J;
}

struct Reflection {
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  double residual = std::numeric_limits<double>::infinity();  // mean distance, raw units
};

// ICP for the reflection of the centred points Xc onto the centred points T (queries: rows of Xc
// in `queries`), from S.
Reflection RefineReflection(const MatrixX3d& Xc, const std::vector<int>& queries,
                            const MatrixX3d& T, Eigen::Matrix3d S, int iterations) {
  MatrixX3d q(queries.size(), 3);
  for (size_t k = 0; k < queries.size(); ++k) q.row(k) = Xc.row(queries[k]);
  std::vector<double> d;
  Reflection r;
  for (int it = 0; it <= iterations; ++it) {
    const std::vector<int> j = NearestRows(q * S.transpose(), T, &d);
    double mean = 0;
    for (double x : d) mean += x;
    mean /= static_cast<double>(d.size());
    if (mean < r.residual) r = {S, mean};
    if (it == iterations) break;
    MatrixX3d t(j.size(), 3);
    for (size_t k = 0; k < j.size(); ++k) t.row(k) = T.row(j[k]);
    S = OptimalReflection(t, q);
  }
  return r;
}

std::vector<int> EvenSample(int n, int count) {
  const int step = std::max(1, n / std::max(1, count));
  std::vector<int> s;
  for (int i = 0; i < n; i += step) s.push_back(i);
  return s;
}

// The best reflection of X about its centroid among ICPs from the planes normal to its principal
// axes, on `samples` points of it.
Reflection BestReflection(const MatrixX3d& X, int samples, int iterations) {
  const MatrixX3d Xc = X.rowwise() - X.colwise().mean();
  const std::vector<int> sample = EvenSample(static_cast<int>(X.rows()), samples);
  MatrixX3d T(sample.size(), 3);
  for (size_t k = 0; k < sample.size(); ++k) T.row(k) = Xc.row(sample[k]);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> pca(Xc.transpose() * Xc);
  Reflection best;
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d n = pca.eigenvectors().col(a);
    const Eigen::Matrix3d S0 = Eigen::Matrix3d::Identity() - 2.0 * n * n.transpose();
    const Reflection r = RefineReflection(Xc, sample, T, S0, iterations);
    if (r.residual < best.residual) best = r;
  }
  return best;
}

// The triangulation's one-rings and each vertex's faces, built once per map: the same for every
// pose of F.
struct Adjacency {
  Adjacency(int num_vertices, const MatrixX3i& F)
      : topo(BuildTopology(num_vertices, F)), faces_of(num_vertices) {
    for (int f = 0; f < F.rows(); ++f)
      for (int k = 0; k < 3; ++k) faces_of[F(f, k)].push_back(f);
  }
  MeshTopology topo;
  std::vector<std::vector<int>> faces_of;  // #V: the faces around each vertex
};

// Closest points of the rows of P on the surface (V, F), each searched among the faces around
// its nearest vertex of V and that vertex's neighbours.
class SurfaceSearch {
 public:
  SurfaceSearch(const MatrixX3d& V, const MatrixX3i& F, const Adjacency& adjacency)
      : V_(V), F_(F), adjacency_(adjacency) {}

  std::vector<SurfacePoint> Closest(const MatrixX3d& P) const {
    const std::vector<int> near = NearestRows(P, V_);
    const MeshTopology& topo = adjacency_.topo;
    std::vector<SurfacePoint> out(P.rows());
    std::vector<int> candidates;
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      candidates = adjacency_.faces_of[near[i]];
      for (int s = topo.ring_offsets[near[i]]; s < topo.ring_offsets[near[i] + 1]; ++s) {
        const std::vector<int>& f = adjacency_.faces_of[topo.ring[s]];
        candidates.insert(candidates.end(), f.begin(), f.end());
      }
      double best = std::numeric_limits<double>::infinity();
      for (int f : candidates) {
        SurfacePoint q =
            ClosestPointOnTriangle(P.row(i), V_.row(F_(f, 0)), V_.row(F_(f, 1)), V_.row(F_(f, 2)));
        const double d = (q.point - P.row(i)).squaredNorm();
        if (d < best) {
          best = d;
          q.face = f;
          out[i] = q;
        }
      }
    }
    return out;
  }

 private:
  const MatrixX3d& V_;
  const MatrixX3i& F_;
  const Adjacency& adjacency_;
};

MatrixX3d Points(const std::vector<SurfacePoint>& s) {
  MatrixX3d P(s.size(), 3);
  for (size_t i = 0; i < s.size(); ++i) P.row(i) = s[i].point;
  return P;
}

}  // namespace

SurfacePoint ClosestPointOnTriangle(const Eigen::RowVector3d& p, const Eigen::RowVector3d& a,
                                    const Eigen::RowVector3d& b, const Eigen::RowVector3d& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5: the Voronoi region of p among the corners,
  // edges and face.
  SurfacePoint r;
  auto at = [&](double u, double v, double w) {
    r.barycentric = Eigen::Vector3d(u, v, w);
    r.point = u * a + v * b + w * c;
    return r;
  };
  const Eigen::RowVector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return at(1, 0, 0);
  const Eigen::RowVector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return at(0, 1, 0);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return at(1 - v, v, 0);
  }
  const Eigen::RowVector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return at(0, 0, 1);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return at(1 - w, 0, w);
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return at(0, 1 - w, w);
  }
  const double denom = va + vb + vc;
  if (!(denom > 0)) return at(1, 0, 0);  // a degenerate triangle: its first corner
  const double v = vb / denom, w = vc / denom;
  return at(1 - v - w, v, w);
}

Result<MirrorMap> FindMirrorMap(const std::vector<MatrixX3d>& poses, const MatrixX3i& F,
                                const MirrorMapOptions& options) {
  if (poses.empty()) return InvalidArgument("mirror map: no poses");
  const Eigen::Index n = poses[0].rows();
  if (n < 4 || F.rows() == 0)
    return InvalidArgument("mirror map: needs a mesh of at least 4 vertices and one face (got " +
                           std::to_string(n) + " vertices, " + std::to_string(F.rows()) +
                           " faces)");
  if (options.fit_weights.empty() || options.icp_samples < 4 || options.fit_solver_iterations < 1)
    return InvalidArgument(
        "mirror map: needs fit weights, at least 4 ICP samples and 1 solver iteration");
  const auto start = std::chrono::steady_clock::now();
  MirrorMap map;
  // 1. The most symmetric pose and its reflection.
  Reflection best;
  for (size_t k = 0; k < poses.size(); ++k) {
    const Reflection r = BestReflection(poses[k], options.icp_samples, options.icp_iterations);
    const double rel = r.residual / BoundingBoxDiagonal(poses[k]);
    if (rel < best.residual) {
      best = {r.S, rel};
      map.reference = static_cast<int>(k);
    }
  }
  const MatrixX3d& X = poses[map.reference];
  const double diagonal = BoundingBoxDiagonal(X);
  const Eigen::RowVector3d c = X.colwise().mean();
  const MatrixX3d Xc = X.rowwise() - c;
  // Refined against every vertex.
  const std::vector<int> sample = EvenSample(static_cast<int>(n), options.icp_samples);
  const Reflection r = RefineReflection(Xc, sample, Xc, best.S, options.icp_iterations);
  map.reflection = r.S;
  map.reflection_residual = r.residual / diagonal;

  // 2. Y: X fitted by ARAP onto the surface of its reflected copy B.
  const MatrixX3d B = (Xc * map.reflection.transpose()).rowwise() + c;
  const Adjacency adjacency(static_cast<int>(n), F);
  const SurfaceSearch on_b(B, F, adjacency);
  ProjectionOptions fit_options;
  fit_options.inner_max_iterations = options.fit_solver_iterations;
  fit_options.newton_fallback = false;  // each update is a few warm-started steps, by design
  Result<ArapProjector> fit = ArapProjector::Create(X, F, fit_options);
  if (!fit.ok())
    return Status(fit.status().code(), "mirror map: pose " + std::to_string(map.reference) +
                                           " as ARAP rest: " + fit.status().message());
  MatrixX3d Y = X;
  // ‖Y − T‖² sums over vertices, E(Y | X) over the surface: weights per 1000 vertices keep the
  // fit's stiffness independent of the resolution.
  for (double w : options.fit_weights) {
    const double mu = w * static_cast<double>(n) / 1000.0;
    for (int it = 0; it < options.fit_iterations; ++it) {
      const MatrixX3d T = Points(on_b.Closest(Y));
      // Already on B (an exactly symmetric template): Y = X is the fit, and the inner solve's
      // relative-change test would only chase rounding.
      if ((T - Y).norm() <= 1e-12 * diagonal * std::sqrt(static_cast<double>(n))) break;
      Result<double> e = fit->SolveForWeight(T, mu, &Y);
      // An inner solve stopped at its cap leaves its best iterate: good enough for a fit whose
      // targets move after it.
      if (!e.ok() && e.status().code() != StatusCode::kNoConvergence)
        return Status(e.status().code(),
                      "mirror map: the ARAP fit failed: " + e.status().message());
    }
  }

  // 3. σ(i): Y_i reflected back, in the frame of X's closest face.
  const std::vector<SurfacePoint> on = on_b.Closest(Y);
  double residual = 0;
  for (Eigen::Index i = 0; i < n; ++i) residual += (on[i].point - Y.row(i)).norm();
  map.fit_residual = residual / static_cast<double>(n) / diagonal;
  const MatrixX3d partners = ((Y.rowwise() - c) * map.reflection).rowwise() + c;
  const std::vector<SurfacePoint> feet = SurfaceSearch(X, F, adjacency).Closest(partners);
  map.face.resize(n);
  map.barycentric.resize(n, 3);
  map.offset.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int f = feet[i].face;
    const Eigen::RowVector3d a = X.row(F(f, 0)), e1 = X.row(F(f, 1)) - a, e2 = X.row(F(f, 2)) - a;
    const Eigen::RowVector3d normal = e1.cross(e2);
    map.face[i] = f;
    if (!(normal.norm() > 0)) {  // a degenerate face: its closest point, no offset
      map.barycentric.row(i) = feet[i].barycentric.transpose();
      map.offset(i) = 0;
      continue;
    }
    const Eigen::RowVector3d unit = normal.normalized();
    const Eigen::RowVector3d d = partners.row(i) - a;
    map.offset(i) = d.dot(unit);
    // The foot d − offset·n in the basis (e1, e2): the 2×2 normal equations.
    Eigen::Matrix2d G;
    G << e1.dot(e1), e1.dot(e2), e1.dot(e2), e2.dot(e2);
    const Eigen::Vector2d vw = G.ldlt().solve(Eigen::Vector2d(d.dot(e1), d.dot(e2)));
    map.barycentric.row(i) << 1 - vw(0) - vw(1), vw(0), vw(1);
  }

  const MatrixX3d M = Mirror(X, F, map);
  const MeshTopology& topo = adjacency.topo;
  std::vector<double> change;
  for (int e = 0; e < topo.num_edges(); ++e) {
    const int i = topo.edges(e, 0), j = topo.edges(e, 1);
    const double l = (X.row(i) - X.row(j)).norm();
    if (l > 0) change.push_back(std::abs((M.row(i) - M.row(j)).norm() / l - 1.0));
  }
  if (change.empty()) return InvalidArgument("mirror map: every edge has zero length");
  std::nth_element(change.begin(), change.begin() + change.size() / 2, change.end());
  map.edge_change = change[change.size() / 2];
  map.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return map;
}

MatrixX3d Mirror(const MatrixX3d& Z, const MatrixX3i& F, const MirrorMap& map) {
  MatrixX3d P(Z.rows(), 3);
  for (Eigen::Index i = 0; i < Z.rows(); ++i) {
    const int f = map.face[i];
    const Eigen::RowVector3d a = Z.row(F(f, 0)), b = Z.row(F(f, 1)), c = Z.row(F(f, 2));
    P.row(i) = map.barycentric(i, 0) * a + map.barycentric(i, 1) * b + map.barycentric(i, 2) * c;
    const Eigen::RowVector3d normal = (b - a).cross(c - a);
    if (map.offset(i) != 0 && normal.norm() > 0) P.row(i) += map.offset(i) * normal.normalized();
  }
  const Eigen::RowVector3d c = Z.colwise().mean();
  return ((P.rowwise() - c) * map.reflection.transpose()).rowwise() + c;
}

}  // namespace glass
