#include <gtest/gtest.h>

#include "shapes/primitives.h"
#include "solvers/newton.h"
#include "test_util.h"

namespace glass {
namespace {

// The bent tube (7040 vertices): local-global and Newton reach the same energy.
TEST(Newton, MatchesLocalGlobalOnTheBentTube) {
  const DeformationProblem p = BentTubeProblem();
  ASSERT_EQ(p.mesh.V.rows(), 7040);
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(lg.ok() && nt.ok());
  // Plain local-global converges linearly (1100 iterations to a 1e-6 change, still 3e-4 above the
  // minimum), so the comparison runs the accelerated variant to a change of 1e-13.
  LocalGlobalOptions lo;
  lo.anderson_depth = 5;
  lo.tolerance = 1e-13;
  MatrixX3d X_lg = p.initial, X_nt = p.initial;
  const SolveReport r_lg = lg->Solve(p.targets, &X_lg, lo);
  ASSERT_TRUE(r_lg.status.ok()) << r_lg.status.message();
  NewtonOptions no;
  no.tolerance = 1e-10;
  no.record_energies = true;
  const SolveReport r_nt = nt->Solve(p.targets, &X_nt, no);
  ASSERT_TRUE(r_nt.status.ok()) << r_nt.status.message();
  EXPECT_LT(std::abs(r_lg.energy - r_nt.energy) / r_nt.energy, 1e-6);
  EXPECT_LT(r_nt.iterations, 20);
  // Newton's energies decrease monotonically.
  for (size_t k = 1; k < r_nt.energies.size(); ++k)
    EXPECT_LE(r_nt.energies[k], r_nt.energies[k - 1]);
  // The gradient vanishes at the free vertices.
  MatrixX3d g;
  nt->energy().Gradient(X_nt, &g);
  for (int v : p.fixed) g.row(v).setZero();
  MatrixX3d g0;
  nt->energy().Gradient(p.initial, &g0);
  EXPECT_LT(g.norm(), 1e-5 * g0.norm());
}

TEST(Newton, ConvergesQuadraticallyNearTheMinimum) {
  const Mesh m = TubeMesh(20, 12, 1.0, 5.0);
  std::vector<int> fixed;
  MatrixX3d targets(24, 3);
  for (int j = 0; j < 12; ++j) {
    fixed.push_back(j);
    targets.row(j) = m.V.row(j);
  }
  for (int j = 0; j < 12; ++j) {
    fixed.push_back(19 * 12 + j);
    targets.row(12 + j) = m.V.row(19 * 12 + j) + Eigen::RowVector3d(0.8, 0, -0.5);
  }
  Result<NewtonSolver> nt = NewtonSolver::Create(m.V, m.F, fixed);
  ASSERT_TRUE(nt.ok());
  MatrixX3d X = m.V;
  NewtonOptions o;
  o.tolerance = 1e-13;  // relative gradient; round-off stops near 1e-15 here
  o.record_energies = true;
  const SolveReport r = nt->Solve(targets, &X, o);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  const double emin = r.energy;
  // Gaps to the minimum shrink superlinearly: some step cuts the gap by 1e-3 or more.
  double best_ratio = 1.0;
  for (size_t k = 1; k + 1 < r.energies.size(); ++k) {
    const double a = r.energies[k - 1] - emin, b = r.energies[k] - emin;
    if (a > 1e-12 * emin && b > 0) best_ratio = std::min(best_ratio, b / a);
  }
  EXPECT_LT(best_ratio, 1e-3);
}

TEST(Newton, EveryHessianModeReachesTheSameMinimum) {
  const Mesh m = CubeSphereMesh(5);
  std::vector<int> fixed;
  std::vector<Eigen::RowVector3d> t;
  for (int i = 0; i < m.V.rows(); ++i) {
    if (m.V(i, 2) > 0.8) {
      fixed.push_back(i);
      t.push_back(m.V.row(i));
    } else if (m.V(i, 2) < -0.8) {
      fixed.push_back(i);
      t.push_back(m.V.row(i) + Eigen::RowVector3d(0.3, 0, -0.2));
    }
  }
  MatrixX3d targets(t.size(), 3);
  for (size_t k = 0; k < t.size(); ++k) targets.row(k) = t[k];
  Result<NewtonSolver> nt = NewtonSolver::Create(m.V, m.F, fixed);
  ASSERT_TRUE(nt.ok());
  std::vector<double> energies;
  for (auto mode : {NewtonOptions::Hessian::kHybrid, NewtonOptions::Hessian::kProjected,
                    NewtonOptions::Hessian::kExact}) {
    MatrixX3d X = m.V;
    NewtonOptions o;
    o.hessian = mode;
    o.tolerance = 1e-9;  // relative gradient: an energy gap ~‖g‖²/λ_min far below 1e-8·E
    o.max_iterations = 500;
    const SolveReport r = nt->Solve(targets, &X, o);
    ASSERT_TRUE(r.status.ok()) << r.status.message();
    energies.push_back(r.energy);
  }
  EXPECT_NEAR(energies[1], energies[0], 1e-8 * energies[0]);
  EXPECT_NEAR(energies[2], energies[0], 1e-8 * energies[0]);
}

// The proximal problem min E(X) + λ‖X − C‖² (the projection's inner solve): first-order optimal
// to round-off, on every vertex (no gauge pinned), and strictly between C and the rest in energy.
TEST(Newton, ProximalProblemIsSolvedToFirstOrderOptimality) {
  const Mesh m = CubeSphereMesh(6);
  MatrixX3d C = test::Perturb(m.V, 0.05, 3);
  Result<NewtonSolver> s = NewtonSolver::Create(m.V, m.F, {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  const double lambda = 0.3;
  MatrixX3d X = C;
  NewtonOptions o;
  o.tolerance = 1e-14;
  o.max_iterations = 200;
  const SolveReport r = s->SolveProximal(MatrixX3d(0, 3), C, lambda, &X, o);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  MatrixX3d g;
  s->energy().Gradient(X, &g);
  g += 2.0 * lambda * (X - C);
  MatrixX3d g0;
  s->energy().Gradient(C, &g0);
  EXPECT_LT(g.norm(), 1e-9 * g0.norm()) << "every vertex moves: no gauge vertex is pinned";
  EXPECT_LT(r.energy, s->energy().Value(C));
  EXPECT_GT(r.energy, 0.0);
  // Control: stopped after one step the gradient is far from zero, so the check can fail.
  MatrixX3d Y = C;
  o.max_iterations = 1;
  s->SolveProximal(MatrixX3d(0, 3), C, lambda, &Y, o);
  s->energy().Gradient(Y, &g);
  g += 2.0 * lambda * (Y - C);
  EXPECT_GT(g.norm(), 1e-6 * g0.norm());
  // Without fixed vertices the plain problem has no unique minimum: an error, not a guess.
  EXPECT_FALSE(s->Solve(MatrixX3d(0, 3), &X).status.ok());
  EXPECT_FALSE(s->SolveProximal(MatrixX3d(0, 3), C, 0.0, &X).status.ok());
}

TEST(NewtonBadInput, BadConstraintsAndGuess) {
  const Mesh m = GridMesh(3, 3);
  EXPECT_FALSE(NewtonSolver::Create(m.V, m.F, {-1}).ok());
  Result<NewtonSolver> nt = NewtonSolver::Create(m.V, m.F, {0});
  ASSERT_TRUE(nt.ok());
  MatrixX3d X = m.V;
  X(4, 0) = INFINITY;
  EXPECT_EQ(nt->Solve(MatrixX3d::Zero(1, 3), &X).status.code(), StatusCode::kInvalidArgument);
}

TEST(NewtonBadInput, OptionsOutOfRangeAreRejected) {
  const Mesh m = GridMesh(3, 3);
  Result<NewtonSolver> nt = NewtonSolver::Create(m.V, m.F, {0});
  ASSERT_TRUE(nt.ok());
  const std::pair<void (*)(NewtonOptions*), const char*> cases[] = {
      {[](NewtonOptions* o) { o->max_iterations = -1; }, "max_iterations must be >= 0"},
      {[](NewtonOptions* o) { o->tolerance = -1e-8; }, "tolerance must be finite and >= 0"},
      {[](NewtonOptions* o) { o->tolerance = INFINITY; }, "tolerance must be finite and >= 0"},
      {[](NewtonOptions* o) { o->local_global_burst = -1; }, "local_global_burst must be >= 0"},
  };
  for (const auto& [mutate, what] : cases) {
    NewtonOptions o;
    mutate(&o);
    MatrixX3d X = m.V;
    const SolveReport r = nt->Solve(m.V.topRows(1), &X, o);
    EXPECT_EQ(r.status.code(), StatusCode::kInvalidArgument) << what;
    EXPECT_NE(r.status.message().find(what), std::string::npos) << r.status.message();
    MatrixX3d Y = m.V;
    EXPECT_EQ(nt->SolveProximal(m.V.topRows(1), m.V, 1.0, &Y, o).status.code(),
              StatusCode::kInvalidArgument)
        << what;
  }
}

}  // namespace
}  // namespace glass
