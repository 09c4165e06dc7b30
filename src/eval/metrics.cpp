#include "eval/metrics.h"

#include <omp.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <thread>

#include "io/normalization.h"
#include "solvers/geometry.h"
#include "solvers/rotation.h"

namespace glass {

std::vector<MatrixX3d> NormalizeEach(const std::vector<MatrixX3d>& poses) {
  std::vector<MatrixX3d> out;
  out.reserve(poses.size());
  for (const MatrixX3d& P : poses) {
    Result<Normalization> n = FitBoundingBox(P);
    out.push_back(n.ok() ? n->Apply(P) : P);  // a zero-size box stays as it is
  }
  return out;
}

double MeanVertexDistance(const MatrixX3d& a, const MatrixX3d& b) {
  return (a - b).rowwise().norm().mean();
}

namespace {

// Σ_v ‖a_v − b_v‖ over all vertices, or a value > limit as soon as the partial sum passes it.
double DistanceSumBelow(const double* a, const double* b, Eigen::Index n, double limit) {
  double sum = 0;
  for (Eigen::Index v = 0; v < n; ++v) {
    const double dx = a[3 * v] - b[3 * v], dy = a[3 * v + 1] - b[3 * v + 1],
                 dz = a[3 * v + 2] - b[3 * v + 2];
    sum += std::sqrt(dx * dx + dy * dy + dz * dz);
    if (sum > limit) return sum;
  }
  return sum;
}

// Coverage as normalised: a first guess per holdout shape from 64 spread vertices, whose exact
// distance then bounds every other candidate's partial sum.
void NormalisedNearest(const std::vector<MatrixX3d>& holdout,
                       const std::vector<MatrixX3d>& generated, int threads, CoverageResult* r) {
  const Eigen::Index n = holdout[0].rows();
  std::vector<Eigen::Index> probe;
  const Eigen::Index step = std::max<Eigen::Index>(1, n / 64);
  for (Eigen::Index v = 0; v < n; v += step) probe.push_back(v);
  const int h = static_cast<int>(holdout.size()), g = static_cast<int>(generated.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int i = 0; i < h; ++i) {
    const MatrixX3d& s = holdout[i];
    int guess = 0;
    double guess_sum = std::numeric_limits<double>::infinity();
    for (int j = 0; j < g; ++j) {
      double sum = 0;
      for (Eigen::Index v : probe) sum += (s.row(v) - generated[j].row(v)).norm();
      if (sum < guess_sum) {
        guess_sum = sum;
        guess = j;
      }
    }
    double best = DistanceSumBelow(s.data(), generated[guess].data(), n,
                                   std::numeric_limits<double>::infinity());
    int best_j = guess;
    for (int j = 0; j < g; ++j) {
      if (j == guess) continue;
      const double sum = DistanceSumBelow(s.data(), generated[j].data(), n, best);
      if (sum < best) {
        best = sum;
        best_j = j;
      }
    }
    r->nearest[i] = best / static_cast<double>(n);
    r->nearest_index[i] = best_j;
  }
}

// Σ_v ‖s_v − R g_v‖ over all vertices of centred poses, or a value > limit as soon as the partial
// sum passes it.
double RotatedDistanceSumBelow(const MatrixX3d& s, const MatrixX3d& g, const Eigen::Matrix3d& R,
                               double limit) {
  double sum = 0;
  for (Eigen::Index v = 0; v < s.rows(); ++v) {
    sum += (s.row(v).transpose() - R * g.row(v).transpose()).norm();
    if (sum > limit) return sum;
  }
  return sum;
}

// Each pose minus its centroid.
std::vector<MatrixX3d> CentreEach(std::vector<MatrixX3d> poses) {
  for (MatrixX3d& P : poses) P.rowwise() -= P.colwise().mean();
  return poses;
}

// Coverage with Alignment::kRigid: every pair's own least-squares rotation, so no cheap first
// guess; the partial sums still stop at the best so far.
void RigidNearest(const std::vector<MatrixX3d>& holdout, const std::vector<MatrixX3d>& generated,
                  int threads, CoverageResult* r) {
  const std::vector<MatrixX3d> hc = CentreEach(holdout), gc = CentreEach(generated);
  const int h = static_cast<int>(hc.size()), g = static_cast<int>(gc.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int i = 0; i < h; ++i) {
    double best = std::numeric_limits<double>::infinity();
    int best_j = 0;
    for (int j = 0; j < g; ++j) {
      // S = Σ_v s_v g_vᵀ: OptimalRotation(S) minimises Σ_v ‖s_v − R g_v‖².
      const Eigen::Matrix3d S = hc[i].transpose() * gc[j];
      const double sum = RotatedDistanceSumBelow(hc[i], gc[j], OptimalRotation(S), best);
      if (sum < best) {
        best = sum;
        best_j = j;
      }
    }
    r->nearest[i] = best / static_cast<double>(hc[i].rows());
    r->nearest_index[i] = best_j;
  }
}

}  // namespace

std::vector<double> NearestDistances(const std::vector<MatrixX3d>& queries,
                                     const std::vector<MatrixX3d>& set, int threads) {
  CoverageResult r;
  r.nearest.assign(queries.size(), 0.0);
  r.nearest_index.assign(queries.size(), -1);
  if (!queries.empty() && !set.empty()) NormalisedNearest(queries, set, std::max(1, threads), &r);
  return r.nearest;
}

Result<CoverageResult> Coverage(const std::vector<MatrixX3d>& holdout_in,
                                const std::vector<MatrixX3d>& generated_in, int threads,
                                Alignment alignment) {
  if (holdout_in.empty() || generated_in.empty())
    return InvalidArgument("coverage: the holdout and the generated set must not be empty");
  const Eigen::Index n = holdout_in[0].rows();
  for (const auto* set : {&holdout_in, &generated_in})
    for (const MatrixX3d& P : *set)
      if (P.rows() != n)
        return InvalidArgument("coverage: poses of " + std::to_string(P.rows()) + " and " +
                               std::to_string(n) + " vertices");
  const std::vector<MatrixX3d> holdout = NormalizeEach(holdout_in);
  const std::vector<MatrixX3d> generated = NormalizeEach(generated_in);
  const int h = static_cast<int>(holdout.size());
  CoverageResult r;
  r.nearest.assign(h, 0.0);
  r.nearest_index.assign(h, -1);
  const int t =
      threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  (alignment == Alignment::kRigid ? RigidNearest : NormalisedNearest)(holdout, generated, t, &r);
  double total = 0;
  for (double d : r.nearest) total += d;
  r.coverage = total / h;
  return r;
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  if (v.size() % 2) return v[mid];
  return 0.5 * (v[mid] + *std::max_element(v.begin(), v.begin() + mid));
}

}  // namespace

Result<NoveltyResult> Novelty(const std::vector<MatrixX3d>& generated,
                              const std::vector<MatrixX3d>& landmarks, int threads,
                              Alignment alignment) {
  if (landmarks.size() < 2) return InvalidArgument("novelty: needs at least two landmarks");
  // Each generated shape's nearest landmark is Coverage with the roles swapped.
  Result<CoverageResult> near = Coverage(generated, landmarks, threads, alignment);
  if (!near.ok()) return near.status();
  NoveltyResult r;
  std::vector<double> fresh;
  for (double d : near->nearest) {
    if (d <= 1e-9) {
      ++r.copies;
    } else {
      fresh.push_back(d);
      r.max = std::max(r.max, d);
    }
  }
  r.median = Median(fresh);
  std::vector<double> spacing;
  for (size_t i = 0; i < landmarks.size(); ++i) {
    std::vector<MatrixX3d> others;
    for (size_t j = 0; j < landmarks.size(); ++j)
      if (j != i) others.push_back(landmarks[j]);
    Result<CoverageResult> c = Coverage({landmarks[i]}, others, threads, alignment);
    if (!c.ok()) return c.status();
    spacing.push_back(c->coverage);
  }
  r.spacing = Median(spacing);
  return r;
}

double MeshSmoothness(const MatrixX3d& V, const MatrixX3i& F) {
  const Eigen::SparseMatrix<double> L = CotangentLaplacian(V, F);
  const Eigen::VectorXd area = VertexAreas(V, F, AreaType::kBarycentric);
  const Eigen::MatrixXd LV = L * Eigen::MatrixXd(V);
  double sum = 0;
  for (Eigen::Index i = 0; i < LV.rows(); ++i)
    if (area(i) > 0) sum += LV.row(i).norm() / area(i);  // isolated vertices contribute nothing
  return 0.5 * sum;
}

double MeanMeshSmoothness(const std::vector<MatrixX3d>& poses, const MatrixX3i& F,
                          SmoothnessScale scale) {
  if (poses.empty()) return 0.0;
  double sum = 0;
  if (scale == SmoothnessScale::kDiagonal) {
    for (const MatrixX3d& P : NormalizeEach(poses)) sum += MeshSmoothness(P, F);
  } else {  // MeshSmoothness(P / s) = s · MeshSmoothness(P); translation changes nothing
    for (const MatrixX3d& P : poses)
      sum += MeshSmoothness(P, F) * std::sqrt(VertexAreas(P, F, AreaType::kBarycentric).sum());
  }
  return sum / static_cast<double>(poses.size());
}

ExtentSummary PoseExtents(const std::vector<MatrixX3d>& poses, const MatrixX3i& F) {
  ExtentSummary r;
  std::vector<double> e;
  for (const MatrixX3d& P : poses) {
    const double area = VertexAreas(P, F, AreaType::kBarycentric).sum();
    if (area > 0) e.push_back(BoundingBoxDiagonal(P) / std::sqrt(area));
  }
  if (e.empty()) return r;
  r.min = *std::min_element(e.begin(), e.end());
  r.max = *std::max_element(e.begin(), e.end());
  for (double x : e) r.mean += x / static_cast<double>(e.size());
  r.median = Median(e);
  return r;
}

std::vector<MatrixX3d> ResampleByArcLength(const std::vector<MatrixX3d>& dense, int count) {
  assert(count >= 2 && dense.size() >= 2);
  std::vector<double> arc(dense.size(), 0.0);
  for (size_t k = 1; k < dense.size(); ++k)
    arc[k] = arc[k - 1] + MeanVertexDistance(dense[k - 1], dense[k]);
  std::vector<MatrixX3d> out;
  size_t k = 0;
  for (int f = 0; f < count; ++f) {
    const double target = arc.back() * f / (count - 1);
    while (k + 1 < dense.size() && std::abs(arc[k + 1] - target) <= std::abs(arc[k] - target)) ++k;
    out.push_back(dense[k]);
  }
  return out;
}

double ConsecutiveDistanceStd(const std::vector<MatrixX3d>& frames) {
  if (frames.size() < 2) return 0.0;
  std::vector<double> d;
  for (size_t k = 1; k < frames.size(); ++k)
    d.push_back(MeanVertexDistance(frames[k - 1], frames[k]));
  double mean = 0, var = 0;
  for (double x : d) mean += x;
  mean /= static_cast<double>(d.size());
  for (double x : d) var += (x - mean) * (x - mean);
  return std::sqrt(var / static_cast<double>(d.size()));
}

}  // namespace glass
