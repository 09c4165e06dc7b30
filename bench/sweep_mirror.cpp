// The measurement behind the mirror images' construction (augment.symmetry, issue 14, session
// 25): for each pose Z of LOW (one triangulation at the run's working resolution, e.g. a run
// folder's landmark files), the library's mirror image (Mirror: Z's partner points in the frames
// of X's faces) against three alternatives, each by its mesh smoothness (the paper's metric, at
// unit diagonal) and its scale-free form (MeshSmoothness × √area: blind to how the pose fills its
// box), both ÷ the pose's own, and its mean distance from Mirror(Z) over the diagonal:
//   - no offsets: the partner points' feet alone, on Z's faces;
//   - transfer: deformation transfer (Sumner & Popović 2004) through the reference X: Z's per-face
//     deformation gradients relative to X, each face of Y = Mirror(X) taking its partner face's
//     (the face of X nearest its centroid reflected back), conjugated by the reflection S and
//     integrated by a Poisson solve on Y's cotangent Laplacian (exact on Z itself through the
//     identity map: "self" below);
//   - smoothed transfer: the same with the gradients' rotations and stretches averaged onto the
//     vertices and blended at the partners (rotations projected back onto SO(3)): no
//     correspondence noise, but its own error on Z itself ("self") is the smoothing.
// With HIGH (the same poses at the input resolution) and MAP (the decimation map, e.g. a
// compare folder's map.txt), also the mirror made at the input resolution and restricted to the
// working one. With --egg, the constructions against a known mirror image instead: a
// mirror-symmetric egg on an asymmetric triangulation, bent sideways by ±b.
//
//   build/bench/sweep_mirror LOW [HIGH MAP]
//   build/bench/sweep_mirror --egg
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "augment/symmetry.h"
#include "eval/metrics.h"
#include "io/dataset.h"
#include "resolution/decimate.h"
#include "shapes/primitives.h"
#include "solvers/geometry.h"
#include "solvers/rotation.h"
#include "solvers/sparse_cholesky.h"

namespace {

using namespace glass;

double Smoothness(const MatrixX3d& P, const MatrixX3i& F) {
  return MeanMeshSmoothness({P}, F, SmoothnessScale::kDiagonal);
}

double ScaleFree(const MatrixX3d& P, const MatrixX3i& F) {
  return MeanMeshSmoothness({P}, F, SmoothnessScale::kArea);
}

double Distance(const MatrixX3d& A, const MatrixX3d& B) {
  return MeanVertexDistance(A, B) / BoundingBoxDiagonal(B);
}

// Sumner and Popović's triangle frame: two edges and the normal scaled by the square root of
// their cross product's length. Columns.
Eigen::Matrix3d Frame(const MatrixX3d& V, const MatrixX3i& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)).transpose();
  const Eigen::Vector3d e1 = V.row(F(f, 1)).transpose() - a, e2 = V.row(F(f, 2)).transpose() - a;
  const Eigen::Vector3d n = e1.cross(e2);
  Eigen::Matrix3d E;
  E << e1, e2, n / std::sqrt(n.norm());
  return E;
}

// Where each vertex and face of the mirrored subject Y finds its partner on X.
struct Correspondence {
  Eigen::Matrix3d S;              // the reflection (column vectors); I for the identity map
  std::vector<int> vertex_face;   // #V: the face of X holding σ(i)
  Eigen::MatrixX3d barycentric;   // #V×3: σ(i) in it
  std::vector<int> face_partner;  // #F: the face of X nearest σ(centroid of face f of Y)
};

Correspondence Identity(const MatrixX3i& F, Eigen::Index n) {
  Correspondence c{Eigen::Matrix3d::Identity(), std::vector<int>(n), Eigen::MatrixX3d::Zero(n, 3),
                   std::vector<int>(F.rows())};
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    c.face_partner[f] = static_cast<int>(f);
    for (int k = 0; k < 3; ++k) {
      c.vertex_face[F(f, k)] = static_cast<int>(f);
      c.barycentric.row(F(f, k)) = Eigen::RowVector3d::Unit(k);
    }
  }
  return c;
}

Correspondence FromMap(const MirrorMap& map, const MatrixX3d& X, const MatrixX3d& Y,
                       const MatrixX3i& F) {
  Correspondence c{map.reflection, map.face, map.barycentric, std::vector<int>(F.rows())};
  const Eigen::RowVector3d centre = X.colwise().mean();
  const MatrixX3d back = ((Y.rowwise() - centre) * map.reflection).rowwise() + centre;
  MatrixX3d cx(F.rows(), 3), cy(F.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    cx.row(f) = (X.row(F(f, 0)) + X.row(F(f, 1)) + X.row(F(f, 2))) / 3.0;
    cy.row(f) = (back.row(F(f, 0)) + back.row(F(f, 1)) + back.row(F(f, 2))) / 3.0;
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Index best = 0;
    (cx.rowwise() - cy.row(f)).rowwise().squaredNorm().minCoeff(&best);
    c.face_partner[f] = static_cast<int>(best);
  }
  return c;
}

// Z's deformation (relative to X) carried onto Y through c and integrated; placed at `centre`.
MatrixX3d Transfer(const MatrixX3d& Z, const MatrixX3d& X, const MatrixX3d& Y, const MatrixX3i& F,
                   const Correspondence& c, bool smoothed, const Eigen::RowVector3d& centre) {
  const Eigen::Index n = Z.rows();
  std::vector<Eigen::Matrix3d> G(F.rows(), Eigen::Matrix3d::Identity());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::FullPivLU<Eigen::Matrix3d> lu(Frame(X, F, f));
    if (lu.isInvertible()) G[f] = Frame(Z, F, f) * lu.inverse();
  }
  std::vector<Eigen::Matrix3d> face_map(F.rows());
  if (!smoothed) {
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      face_map[f] = c.S * G[c.face_partner[f]] * c.S.transpose();
  } else {
    std::vector<Eigen::Matrix3d> R(n, Eigen::Matrix3d::Zero()), U(n, Eigen::Matrix3d::Zero());
    Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Matrix3d Rf = OptimalRotation(G[f]);
      const double a = Frame(X, F, f).col(2).squaredNorm();  // the face's doubled area
      for (int k = 0; k < 3; ++k) {
        R[F(f, k)] += a * Rf;
        U[F(f, k)] += a * Rf.transpose() * G[f];
        w(F(f, k)) += a;
      }
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      R[i] = OptimalRotation(R[i]);
      U[i] /= w(i);
    }
    std::vector<Eigen::Matrix3d> Rm(n), Um(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Matrix3d r = Eigen::Matrix3d::Zero(), u = Eigen::Matrix3d::Zero();
      for (int k = 0; k < 3; ++k) {
        r += c.barycentric(i, k) * R[F(c.vertex_face[i], k)];
        u += c.barycentric(i, k) * U[F(c.vertex_face[i], k)];
      }
      Rm[i] = c.S * OptimalRotation(r) * c.S.transpose();
      Um[i] = c.S * u * c.S.transpose();
    }
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      face_map[f] = OptimalRotation(Rm[F(f, 0)] + Rm[F(f, 1)] + Rm[F(f, 2)]) *
                    ((Um[F(f, 0)] + Um[F(f, 1)] + Um[F(f, 2)]) / 3.0);
  }
  // min Σ_f Σ_edges ½cot θ ‖(p_i − p_j) − M_f (y_i − y_j)‖²: each face's term is its Dirichlet
  // energy (PSD at any angles), so the normal equations' matrix is Y's raw cotangent Laplacian;
  // vertex 0 held at the origin (its row and column the identity's), then the whole translated.
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int o = F(f, k), i = F(f, (k + 1) % 3), j = F(f, (k + 2) % 3);
      const Eigen::Vector3d u = (Y.row(i) - Y.row(o)).transpose(),
                            v = (Y.row(j) - Y.row(o)).transpose();
      if (!(u.cross(v).norm() > 0)) continue;
      const double w = 0.5 * u.dot(v) / u.cross(v).norm();
      const Eigen::RowVector3d r =
          w * (face_map[f] * (Y.row(i) - Y.row(j)).transpose()).transpose();
      b.row(i) += r;
      b.row(j) -= r;
    }
  b.row(0).setZero();
  Eigen::SparseMatrix<double> L = CotangentLaplacian(Y, F);
  L.prune([](Eigen::Index i, Eigen::Index j, double) { return i != 0 && j != 0; });
  L.coeffRef(0, 0) = 1.0;
  SparseCholesky chol;
  Eigen::MatrixXd P;
  if (!chol.Factorize(L).ok() || !chol.Solve(b, &P).ok())
    return MatrixX3d::Constant(n, 3, std::numeric_limits<double>::quiet_NaN());
  MatrixX3d out = P;
  return out.rowwise() + (centre - out.colwise().mean());
}

int Egg() {
  // EggMesh turned 20° and tapered: a mirror-symmetric surface on an asymmetric triangulation,
  // whose pose bent by b has the one bent by −b as its true mirror image, vertex by vertex.
  const Mesh sphere = EggMesh(16, 0.0, 20.0, 0.25);
  const std::vector<double> bends = {0.0, 0.4, 0.8, -1.2};
  std::vector<MatrixX3d> poses;
  for (double b : bends) poses.push_back(EggMesh(16, b, 20.0, 0.25).V);
  const MatrixX3i& F = sphere.F;
  Result<MirrorMap> map = FindMirrorMap(poses, F);
  if (!map.ok()) {
    std::fprintf(stderr, "egg: %s\n", map.status().message().c_str());
    return 1;
  }
  const MatrixX3d& X = poses[map->reference];
  const MatrixX3d Y = Mirror(X, F, *map);
  const Correspondence mirror = FromMap(*map, X, Y, F);
  std::printf(
      "egg (%lld vertices, an asymmetric triangulation), map on pose %d: against the "
      "true mirror image, smoothness ÷ its / distance ÷ diagonal\n",
      static_cast<long long>(X.rows()), map->reference);
  std::printf("%6s | %-16s | %-16s | %-16s\n", "bend", "frames (Mirror)", "transfer",
              "smoothed transfer");
  for (size_t k = 0; k < bends.size(); ++k) {
    // Each construction reflects across the plane through the pose's centroid, the truth
    // across y = 0: the same up to a translation.
    const MatrixX3d a = Mirror(poses[k], F, *map);
    MatrixX3d truth = EggMesh(16, -bends[k], 20.0, 0.25).V;
    truth = truth.rowwise() + (a.colwise().mean() - truth.colwise().mean());
    const Eigen::RowVector3d centre = a.colwise().mean();
    const MatrixX3d v[3] = {a, Transfer(poses[k], X, Y, F, mirror, false, centre),
                            Transfer(poses[k], X, Y, F, mirror, true, centre)};
    std::printf("%6.2f", bends[k]);
    for (const MatrixX3d& m : v)
      std::printf(" | %5.3f / %.1e", Smoothness(m, F) / Smoothness(truth, F), Distance(m, truth));
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "--egg") return Egg();
  if (argc != 2 && argc != 4) {
    std::fprintf(stderr, "usage: sweep_mirror LOW [HIGH MAP]\n");
    return 2;
  }
  Result<Dataset> low = LoadDataset(argv[1]);
  if (!low.ok()) {
    std::fprintf(stderr, "%s\n", low.status().message().c_str());
    return 1;
  }
  const MatrixX3i& F = low->F;
  Result<MirrorMap> map = FindMirrorMap(low->poses, F);
  if (!map.ok()) {
    std::fprintf(stderr, "%s\n", map.status().message().c_str());
    return 1;
  }
  const MatrixX3d& X = low->poses[map->reference];
  const MatrixX3d Y = Mirror(X, F, *map);
  const Correspondence mirror = FromMap(*map, X, Y, F), self = Identity(F, X.rows());
  MirrorMap flat = *map;
  flat.offset.setZero();
  std::printf(
      "map on pose %d (%.1f s); smoothness ÷ the pose's / scale-free ÷ the pose's / "
      "distance from Mirror(Z) ÷ diagonal\n",
      map->reference, map->seconds);
  std::printf("%4s | %-22s | %-22s | %-22s | %-22s | %s\n", "pose", "frames (Mirror)", "no offsets",
              "transfer", "smoothed transfer", "self: transfer, smoothed");
  for (int k = 0; k < low->num_poses(); ++k) {
    const MatrixX3d& Z = low->poses[k];
    const MatrixX3d a = Mirror(Z, F, *map);
    const Eigen::RowVector3d centre = a.colwise().mean();
    const MatrixX3d v[4] = {a, Mirror(Z, F, flat), Transfer(Z, X, Y, F, mirror, false, centre),
                            Transfer(Z, X, Y, F, mirror, true, centre)};
    const double s = Smoothness(Z, F), sf = ScaleFree(Z, F);
    std::printf("%4d", k);
    for (const MatrixX3d& m : v)
      std::printf(" | %5.3f / %5.3f / %.1e", Smoothness(m, F) / s, ScaleFree(m, F) / sf,
                  Distance(m, a));
    const Eigen::RowVector3d zc = Z.colwise().mean();
    std::printf(" | %.1e, %.1e\n", Distance(Transfer(Z, X, X, F, self, false, zc), Z),
                Distance(Transfer(Z, X, X, F, self, true, zc), Z));
  }
  if (argc == 4) {
    Result<Dataset> high = LoadDataset(argv[2]);
    Result<std::vector<int>> to = ReadIndexMap(argv[3]);
    if (!high.ok() || !to.ok()) {
      std::fprintf(stderr, "%s\n", (!high.ok() ? high.status() : to.status()).message().c_str());
      return 1;
    }
    Result<MirrorMap> hm = FindMirrorMap(high->poses, high->F);
    if (!hm.ok()) {
      std::fprintf(stderr, "%s\n", hm.status().message().c_str());
      return 1;
    }
    std::printf("map at the input resolution on pose %d (%.1f s)\n", hm->reference, hm->seconds);
    for (int k = 0; k < low->num_poses(); ++k) {
      const MatrixX3d& Z = low->poses[k];
      const MatrixX3d h = RestrictToSubset(Mirror(high->poses[k], high->F, *hm), *to);
      std::printf("%4d | input resolution, restricted: %5.3f / %5.3f / %.1e\n", k,
                  Smoothness(h, F) / Smoothness(Z, F), ScaleFree(h, F) / ScaleFree(Z, F),
                  Distance(h, Mirror(Z, F, *map)));
    }
  }
  return 0;
}
