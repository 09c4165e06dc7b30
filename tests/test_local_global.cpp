#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "shapes/primitives.h"
#include "solvers/local_global.h"
#include "test_util.h"

namespace glass {
namespace {

DeformationProblem SmallBend() { return test::SmallBendProblem(); }

TEST(LocalGlobal, EnergyDecreasesMonotonically) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok()) << s.status().message();
  for (int depth : {0, 5}) {
    MatrixX3d X = p.initial;
    LocalGlobalOptions o;
    o.record_energies = true;
    o.anderson_depth = depth;
    o.tolerance = 1e-9;
    const SolveReport r = s->Solve(p.targets, &X, o);
    ASSERT_TRUE(r.status.ok()) << r.status.message();
    ASSERT_EQ(static_cast<int>(r.energies.size()), r.iterations + 1);
    for (size_t k = 1; k < r.energies.size(); ++k)
      EXPECT_LE(r.energies[k], r.energies[k - 1] * (1 + 1e-14))
          << "depth " << depth << " iteration " << k;
    EXPECT_LT(r.energies.back(), 0.5 * r.energies.front());
    EXPECT_NEAR(r.energy, s->energy().Value(X), 1e-14 * r.energy);
    EXPECT_DOUBLE_EQ(r.relative_energy, r.energy / s->energy().rest_norm());
  }
}

TEST(LocalGlobal, ConstraintsAreHeldExactly) {
  const DeformationProblem p = SmallBend();
  MatrixX3d X = p.mesh.V;
  const SolveReport r = ArapDeform(p.mesh.V, p.mesh.F, p.fixed, p.targets, &X);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  for (size_t k = 0; k < p.fixed.size(); ++k) EXPECT_EQ(X.row(p.fixed[k]), p.targets.row(k));
}

TEST(LocalGlobal, AndersonReachesPlainFixedPointFaster) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  LocalGlobalOptions plain, accel;
  plain.tolerance = accel.tolerance = 1e-12;
  plain.max_iterations = 200000;
  accel.anderson_depth = 5;
  MatrixX3d X1 = p.initial, X2 = p.initial;
  const SolveReport r1 = s->Solve(p.targets, &X1, plain);
  const SolveReport r2 = s->Solve(p.targets, &X2, accel);
  ASSERT_TRUE(r1.status.ok() && r2.status.ok());
  EXPECT_LT(r2.iterations, r1.iterations);
  EXPECT_NEAR(r2.energy, r1.energy, 1e-8 * r1.energy);
}

TEST(LocalGlobal, RigidTargetsGiveZeroEnergy) {
  const Mesh m = CubeSphereMesh(4);
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  std::vector<int> fixed;
  MatrixX3d targets(0, 3);
  for (int i = 0; i < m.V.rows(); i += 9) fixed.push_back(i);
  targets.resize(fixed.size(), 3);
  for (size_t k = 0; k < fixed.size(); ++k) targets.row(k) = m.V.row(fixed[k]) * Q.transpose();
  MatrixX3d X = m.V;
  LocalGlobalOptions o;
  o.tolerance = 1e-14;
  o.anderson_depth = 5;
  const SolveReport r = ArapDeform(m.V, m.F, fixed, targets, &X, o);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_LT(r.relative_energy, 1e-20);
  EXPECT_LT((X - m.V * Q.transpose()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LocalGlobal, UnconstrainedComponentIsPinnedNotSingular) {
  // No constraint at all: the gauge vertex keeps the system SPD and a rest guess stays at rest.
  const Mesh m = CubeSphereMesh(3);
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(m.V, m.F, {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->constraints().gauge.size(), 1u);
  MatrixX3d X = test::Perturb(m.V, 0.05, 3);
  const Eigen::RowVector3d pinned = X.row(s->constraints().gauge[0]);
  const SolveReport r = s->Solve(MatrixX3d(0, 3), &X, {});
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_EQ(X.row(s->constraints().gauge[0]), pinned);
  EXPECT_LT(r.relative_energy, 1e-6);
}

TEST(LocalGlobal, IterationCapIsReportedAsNoConvergence) {
  const DeformationProblem p = SmallBend();
  MatrixX3d X = p.initial;
  LocalGlobalOptions o;
  o.max_iterations = 3;
  o.tolerance = 1e-15;
  const SolveReport r = ArapDeform(p.mesh.V, p.mesh.F, p.fixed, p.targets, &X, o);
  EXPECT_EQ(r.status.code(), StatusCode::kNoConvergence);
  EXPECT_EQ(r.iterations, 3);
}

TEST(LocalGlobalBadInput, ConstraintIndexOutOfRange) {
  const Mesh m = GridMesh(3, 3);
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(m.V, m.F, {0, 99});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("99"), std::string::npos) << s.status().message();
}

// Every solver is created through LocalGlobalSolver::Create (Newton, Ceres and the transfer too):
// a face index out of range or a non-finite rest position is a Status there, never a read past V.
TEST(LocalGlobalBadInput, FaceIndexOutOfRangeOrNonFiniteRestMesh) {
  const Mesh m = GridMesh(3, 3);
  const int n = static_cast<int>(m.V.rows());
  for (const int bad : {-1, n}) {
    MatrixX3i F = m.F;
    F(2, 1) = bad;
    Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(m.V, F, {0});
    ASSERT_FALSE(s.ok());
    EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(
        s.status().message().find("face index is out of range [0, " + std::to_string(n) + ")"),
        std::string::npos)
        << s.status().message();
  }
  MatrixX3d V = m.V;
  V(4, 2) = NAN;
  EXPECT_NE(LocalGlobalSolver::Create(V, m.F, {0}).status().message().find("NaN or Inf"),
            std::string::npos);
}

TEST(LocalGlobalBadInput, RepeatedConstraint) {
  const Mesh m = GridMesh(3, 3);
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(m.V, m.F, {2, 2});
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("twice"), std::string::npos);
}

TEST(LocalGlobalBadInput, TargetCountAndNanTargets) {
  const Mesh m = GridMesh(3, 3);
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(m.V, m.F, {0, 1});
  ASSERT_TRUE(s.ok());
  MatrixX3d X = m.V;
  EXPECT_EQ(s->Solve(MatrixX3d::Zero(1, 3), &X).status.code(), StatusCode::kInvalidArgument);
  MatrixX3d t = MatrixX3d::Zero(2, 3);
  t(1, 2) = NAN;
  EXPECT_EQ(s->Solve(t, &X).status.code(), StatusCode::kInvalidArgument);
  MatrixX3d wrong(3, 3);
  EXPECT_EQ(s->Solve(MatrixX3d::Zero(2, 3), &wrong).status.code(), StatusCode::kInvalidArgument);
}

// The default stop is first-order optimality: the exact gradient over the free vertices, at the
// returned pose, is below tolerance · max(‖∇E(X₀)‖, G), and the report says so.
TEST(LocalGlobal, GradientStopReachesTheRequestedGradient) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  for (int depth : {0, 5}) {
    MatrixX3d X = p.initial;
    LocalGlobalOptions o;
    o.anderson_depth = depth;
    o.tolerance = 1e-7;
    const SolveReport r = s->Solve(p.targets, &X, o);
    ASSERT_TRUE(r.status.ok()) << r.status.message();
    MatrixX3d g;
    s->energy().Gradient(X, &g);
    const double norm = FreeGradientNorm(g, s->constraints().free);
    // Two round-off paths (the loop's 2(A_ff u − b(R)) and the energy's edge sums): their
    // difference is round-off of terms of the size of G.
    EXPECT_NEAR(norm, r.gradient_norm, 1e-12 * s->energy().gradient_scale());
    EXPECT_LE(norm, 1e-7 * std::max(r.initial_gradient_norm, s->energy().gradient_scale()));
    EXPECT_GT(r.initial_gradient_norm, 1e3 * norm);
    EXPECT_DOUBLE_EQ(r.gradient_scale, s->energy().gradient_scale());
  }
}

// The old rule stops on a slow linear phase: at the same tolerance, its result is far from
// first-order optimal (the reason for the new default), yet still reported with its gradient.
TEST(LocalGlobal, RelativeChangeStopIsFarFromOptimalAndReportsIt) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  MatrixX3d Xc = p.initial, Xg = p.initial;
  LocalGlobalOptions o;
  o.stop = StopRule::kRelativeChange;
  o.tolerance = 1e-6;
  const SolveReport rc = s->Solve(p.targets, &Xc, o);
  o.stop = StopRule::kGradient;
  const SolveReport rg = s->Solve(p.targets, &Xg, o);
  ASSERT_TRUE(rc.status.ok() && rg.status.ok());
  // Measured: 2.3e-5 against the 1e-6 asked for, with the same number as tolerance.
  EXPECT_LE(rg.relative_gradient(), 1e-6);
  EXPECT_GT(rc.relative_gradient(), 10 * 1e-6);
  EXPECT_GT(rc.energy, rg.energy);
  MatrixX3d g;
  s->energy().Gradient(Xc, &g);
  EXPECT_NEAR(FreeGradientNorm(g, s->constraints().free), rc.gradient_norm,
              1e-12 * s->energy().gradient_scale());
}

// Anderson's safeguard: with it every iterate lowers E; without it the accelerated iterates of
// this bend raise E at some iteration (what the safeguard prevents), and the safeguarded run ends
// no higher than plain local-global after the same number of iterations.
TEST(LocalGlobal, AndersonSafeguardKeepsTheDecreaseThatUnsafeguardedAndersonLoses) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  auto run = [&](int depth, bool safeguard) {
    MatrixX3d X = p.initial;
    LocalGlobalOptions o;
    o.anderson_depth = depth;
    o.anderson_safeguard = safeguard;
    o.max_iterations = 60;
    o.tolerance = 1e-300;
    o.record_energies = true;
    return s->Solve(p.targets, &X, o);
  };
  const SolveReport plain = run(0, true), safe = run(5, true), unsafe = run(5, false);
  auto rises = [](const std::vector<double>& e) {
    int n = 0;
    for (size_t k = 1; k < e.size(); ++k) n += e[k] > e[k - 1];
    return n;
  };
  EXPECT_EQ(rises(safe.energies), 0);
  EXPECT_GT(rises(unsafe.energies), 0);
  EXPECT_LE(safe.energy, plain.energy);
}

// Either least-squares method of Anderson (the incremental normal equations, the default, and
// the pivoted QR of the projection) and plain local-global reach the same minimum to the
// requested gradient: a relative gradient of 1e-8 bounds the energy gap by ~‖g‖²/(2λ_min E), far
// below 1e-7 (as in solver_comparison's test).
TEST(LocalGlobal, AndersonReachesTheMinimumWithEitherLeastSquaresMethod) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  auto run = [&](int depth, AndersonLeastSquares method) {
    MatrixX3d X = p.initial;
    LocalGlobalOptions o;
    o.anderson_depth = depth;
    o.anderson_least_squares = method;
    o.tolerance = 1e-8;
    o.max_iterations = 100000;
    return s->Solve(p.targets, &X, o);
  };
  const SolveReport plain = run(0, AndersonLeastSquares::kPivotedQr);
  ASSERT_TRUE(plain.status.ok()) << plain.status.message();
  for (AndersonLeastSquares method :
       {AndersonLeastSquares::kNormalEquations, AndersonLeastSquares::kPivotedQr}) {
    for (int depth : {3, 5, 8}) {
      const SolveReport r = run(depth, method);
      SCOPED_TRACE(std::to_string(depth));
      ASSERT_TRUE(r.status.ok()) << r.status.message();
      EXPECT_LE(r.relative_gradient(), 1e-8);
      EXPECT_LT(std::abs(r.energy - plain.energy), 1e-7 * plain.energy);
      EXPECT_LT(r.iterations, plain.iterations / 3);
    }
  }
}

// Plain local-global with the gradient rule skips the energy in its loop and evaluates it once at
// the result: the reported energy is E at the returned X (as Value computes it there), whether or
// not the energies are recorded (which evaluates them every iteration).
TEST(LocalGlobal, ReportedEnergyIsTheEnergyOfTheResult) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  for (bool record : {false, true}) {
    MatrixX3d X = p.initial;
    LocalGlobalOptions o;
    o.max_iterations = 40;
    o.tolerance = 1e-300;
    o.record_energies = record;
    const SolveReport r = s->Solve(p.targets, &X, o);
    EXPECT_EQ(r.iterations, 40);
    // Value refits the rotations from the identity: they agree to ~1e-15, E to round-off.
    EXPECT_NEAR(r.energy, s->energy().Value(X), 1e-13 * r.energy);
    if (record) EXPECT_EQ(r.energy, r.energies.back());
    EXPECT_LT(r.energy, s->energy().Value(p.initial));
  }
}

// Options out of range are a Status before any work (a depth of 10^6 would allocate a history of
// #V×3×10^6 doubles), the pose untouched; a tolerance of 0 is valid (run to the cap).
TEST(LocalGlobalBadInput, OptionsOutOfRangeAreRejected) {
  const DeformationProblem p = SmallBend();
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(s.ok());
  const std::pair<void (*)(LocalGlobalOptions*), const char*> cases[] = {
      {[](LocalGlobalOptions* o) { o->max_iterations = -1; }, "max_iterations must be >= 0"},
      {[](LocalGlobalOptions* o) { o->tolerance = -1; }, "tolerance must be finite and >= 0"},
      {[](LocalGlobalOptions* o) { o->tolerance = NAN; }, "tolerance must be finite and >= 0"},
      {[](LocalGlobalOptions* o) { o->anderson_depth = -1; }, "anderson_depth = -1: must be in"},
      {[](LocalGlobalOptions* o) { o->anderson_depth = 1000000; },
       "anderson_depth = 1000000: must be in [0, 100]"},
  };
  for (const auto& [mutate, what] : cases) {
    LocalGlobalOptions o;
    mutate(&o);
    MatrixX3d X = p.initial;
    const SolveReport r = s->Solve(p.targets, &X, o);
    EXPECT_EQ(r.status.code(), StatusCode::kInvalidArgument) << what;
    EXPECT_NE(r.status.message().find(what), std::string::npos) << r.status.message();
    EXPECT_EQ(X, p.initial);
  }
  LocalGlobalOptions zero;
  zero.tolerance = 0;
  zero.max_iterations = 5;
  MatrixX3d X = p.initial;
  const SolveReport r = s->Solve(p.targets, &X, zero);
  EXPECT_EQ(r.status.code(), StatusCode::kNoConvergence);
  EXPECT_EQ(r.iterations, 5);
}

}  // namespace
}  // namespace glass
