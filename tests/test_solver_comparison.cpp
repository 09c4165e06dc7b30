#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "shapes/primitives.h"
#include "solvers/solver_comparison.h"
#include "test_util.h"

namespace glass {
namespace {

// A 60° bend of a 24-ring tube: every solver, one row each, all at the same minimum.
TEST(SolverComparison, EverySolverReachesTheSameCertifiedMinimum) {
  const DeformationProblem p = test::SmallBendProblem();
  SolverComparisonOptions o;
  std::vector<std::string> progress;  // on_row: each solver as it finishes, with the total
  o.on_row = [&](const SolverRow& r, int done, int total) {
    progress.push_back(r.name + " " + std::to_string(done) + "/" + std::to_string(total));
  };
  Result<std::vector<SolverRow>> rows =
      CompareSolvers(p.mesh.V, p.mesh.F, p.fixed, p.targets, p.initial, o);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  const std::vector<std::string> names = {"local-global",
                                          "anderson",
                                          "newton",
                                          "ceres-analytic-iterative-schur",
                                          "ceres-analytic-sparse-schur",
                                          "ceres-analytic-sparse-normal",
                                          "ceres-autodiff-iterative-schur",
                                          "ceres-autodiff-sparse-schur",
                                          "ceres-autodiff-sparse-normal",
                                          "ceres-reduced-plain-start",
                                          "ceres-reduced-gn-plain-start"};
  ASSERT_EQ(rows->size(), names.size());
  ASSERT_EQ(progress.size(), names.size());
  for (size_t k = 0; k < names.size(); ++k)
    EXPECT_EQ(progress[k], names[k] + " " + std::to_string(k + 1) + "/11");
  double min_gap = 1.0;
  for (size_t k = 0; k < names.size(); ++k) {
    const SolverRow& r = (*rows)[k];
    SCOPED_TRACE(r.name);
    EXPECT_EQ(r.name, names[k]);
    // Ceres' joint rows stop on its own tests and may end at their iteration cap; the others
    // stop on the exact gradient and must converge.
    if (k < 3 || k >= names.size() - 2) {
      EXPECT_TRUE(r.report.status.ok()) << r.report.status.message();
      EXPECT_LE(r.report.relative_gradient(), o.tolerance);
    }
    // A relative gradient of 1e-8 bounds the energy gap by ~‖g‖²/(2λ_min E): far below 1e-7.
    EXPECT_GE(r.gap, 0.0);
    EXPECT_LT(r.gap, 1e-7);
    min_gap = std::min(min_gap, r.gap);
    ASSERT_TRUE(r.hessian_ok) << r.hessian_message;
    EXPECT_TRUE(r.hessian.positive_definite);
    ASSERT_EQ(r.hessian.smallest.size(), 3u);
    EXPECT_GT(r.hessian.smallest[0], 0.0);
    EXPECT_EQ(r.X.rows(), p.mesh.V.rows());
    EXPECT_GE(r.threads, 1);
  }
  EXPECT_EQ(min_gap, 0.0);
}

// A candidate for projecting onto m: m.V plus seeded Gaussian noise (returned in *noise if given)
// scaled to E_rel = 3e-4, between τ = 1e-5 and the reject level (E_rel grows like ε² for small ε).
MatrixX3d NoisyCandidate(const Mesh& m, MatrixX3d* noise_out = nullptr) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  MatrixX3d noise(m.V.rows(), 3);
  for (int i = 0; i < noise.rows(); ++i)
    for (int c = 0; c < 3; ++c) noise(i, c) = normal(rng);
  const double e1 = ArapEnergy(m.V, m.F).RelativeValue(m.V + 0.01 * noise);
  if (noise_out) *noise_out = noise;
  return m.V + 0.01 * std::sqrt(3e-4 / e1) * noise;
}

// The pair form: every projection solver lands in the τ band at the same nearest shape, and its
// first-order condition 2(X − W*) + μ∇E = 0 holds.
TEST(SolverComparison, EveryProjectionSolverFindsTheSameNearestShape) {
  const Mesh m = TubeMesh(12, 10, 1.0, 4.0);
  MatrixX3d noise;
  const MatrixX3d candidate = NoisyCandidate(m, &noise);
  ProjectionOptions o;
  Result<std::vector<SolverRow>> rows = CompareProjectionSolvers(m.V, m.F, candidate, o);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 4u);
  EXPECT_EQ((*rows)[0].name, "local-global");
  EXPECT_EQ((*rows)[1].name, "newton");
  EXPECT_EQ((*rows)[2].name, "ceres-analytic");
  EXPECT_EQ((*rows)[3].name, "ceres-autodiff");
  for (const SolverRow& r : *rows) {
    SCOPED_TRACE(r.name);
    EXPECT_TRUE(r.report.status.ok()) << r.report.status.message();
    EXPECT_LE(r.report.relative_energy, o.tolerance * (1 + 1e-12));
    EXPECT_GE(r.report.relative_energy, o.tolerance * (1 - o.relative_accuracy));
    EXPECT_LT(r.gap, 1e-3);  // the μ search stops within relative_accuracy of τ
    EXPECT_GT(r.mu, 0.0);
    EXPECT_LT(r.report.relative_gradient(), 1e-5);
    ASSERT_TRUE(r.hessian_ok) << r.hessian_message;
    EXPECT_TRUE(r.hessian.positive_definite);
  }
  // Already feasible or rejected: nothing to compare.
  EXPECT_FALSE(CompareProjectionSolvers(m.V, m.F, m.V, o).ok());
  EXPECT_FALSE(CompareProjectionSolvers(m.V, m.F, m.V + 0.5 * noise, o).ok());
}

// A projection solver that ends without a feasible shape (here local-global, its inner solve
// capped at one iteration with no Newton fallback) leaves X = W*, at distance 0. It has no gap,
// distance, μ, gradient or Hessian check, and the others' gaps are measured among themselves
// (before, its distance 0 was "the best" and every gap read 0). Progress is reported per row.
TEST(SolverComparison, AProjectionWithoutAResultHasNoGapAndIsNotTheBest) {
  const Mesh m = TubeMesh(12, 10, 1.0, 4.0);
  const MatrixX3d candidate = NoisyCandidate(m);
  ProjectionOptions o;
  o.inner_max_iterations = 1;  // local-global only
  std::vector<std::string> progress;
  Result<std::vector<SolverRow>> rows = CompareProjectionSolvers(
      m.V, m.F, candidate, o, true, [&](const SolverRow& r, int done, int total) {
        progress.push_back(r.name + " " + std::to_string(done) + "/" + std::to_string(total));
      });
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  EXPECT_EQ(progress, (std::vector<std::string>{"local-global 1/4", "newton 2/4",
                                                "ceres-analytic 3/4", "ceres-autodiff 4/4"}));
  const SolverRow& lg = (*rows)[0];
  EXPECT_FALSE(lg.report.status.ok());
  EXPECT_FALSE(lg.has_result);
  EXPECT_TRUE(std::isnan(lg.gap));
  EXPECT_TRUE(std::isnan(lg.distance));
  EXPECT_TRUE(std::isnan(lg.mu));
  EXPECT_TRUE(std::isnan(lg.report.gradient_norm));
  EXPECT_FALSE(lg.hessian_ok);
  double min_gap = INFINITY;
  for (size_t k = 1; k < rows->size(); ++k) {
    const SolverRow& r = (*rows)[k];
    SCOPED_TRACE(r.name);
    EXPECT_TRUE(r.has_result);
    EXPECT_TRUE(r.report.status.ok()) << r.report.status.message();
    EXPECT_GT(r.distance, 0.0);
    EXPECT_GE(r.gap, 0.0);
    EXPECT_LT(r.gap, 1e-3);
    min_gap = std::min(min_gap, r.gap);
  }
  EXPECT_EQ(min_gap, 0.0);
}

TEST(SolverComparisonBadInput, NoFixedVertexOrWrongInitialSizeIsAnError) {
  const Mesh m = TubeMesh(6, 6, 1.0, 3.0);
  EXPECT_FALSE(CompareSolvers(m.V, m.F, {}, MatrixX3d(0, 3), m.V).ok());
  EXPECT_FALSE(CompareSolvers(m.V, m.F, {0}, m.V.topRows(1), m.V.topRows(5)).ok());
}

}  // namespace
}  // namespace glass
