#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "io/mesh_io.h"
#include "shapes/primitives.h"
#include "solvers/ceres_arap.h"
#include "solvers/local_global.h"
#include "solvers/newton.h"
#include "test_util.h"

namespace glass {
namespace {

TEST(CeresArap, AnalyticJacobiansPassGradientCheckerAndMatchAutodiff) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    double v[3], xi[3], xj[3], q[4];
    for (int k = 0; k < 3; ++k) {
      v[k] = n(rng);
      xi[k] = n(rng);
      xj[k] = n(rng);
    }
    Eigen::Quaterniond quat(n(rng), n(rng), n(rng), n(rng));
    quat.normalize();
    q[0] = quat.w();
    q[1] = quat.x();
    q[2] = quat.y();
    q[3] = quat.z();
    const double w = 0.3 + std::abs(n(rng));
    const EdgeResidualCheck an = EvaluateEdgeResidual(false, w, v, xi, xj, q);
    const EdgeResidualCheck ad = EvaluateEdgeResidual(true, w, v, xi, xj, q);
    EXPECT_TRUE(an.gradient_checker_ok) << "max relative error " << an.gradient_checker_error;
    EXPECT_TRUE(ad.gradient_checker_ok) << "max relative error " << ad.gradient_checker_error;
    // The residual is √w ((x_i − x_j) − R v).
    const Eigen::Vector3d rv = quat.toRotationMatrix() * Eigen::Vector3d(v[0], v[1], v[2]);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(an.residual[k], std::sqrt(w) * (xi[k] - xj[k] - rv(k)), 1e-14);
      EXPECT_NEAR(an.residual[k], ad.residual[k], 1e-14);
    }
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(an.jacobian_xi[k], ad.jacobian_xi[k], 1e-14);
      EXPECT_NEAR(an.jacobian_xj[k], ad.jacobian_xj[k], 1e-14);
    }
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(an.jacobian_q[k], ad.jacobian_q[k], 1e-13);
  }
}

// The rotations-eliminated blocks: Σ_i ‖r_i‖² is E(X), and their Jacobians (dR/dX included)
// match central differences; without dR/dX (the negative control) the checker rejects them.
TEST(CeresArap, ReducedRingJacobiansMatchCentralDifferencesAndFailWithoutTheRotationDerivative) {
  const DeformationProblem p = test::SmallBendProblem();
  const MatrixX3d X = test::Perturb(p.initial, 0.01, 4);
  const ArapEnergy E(p.mesh.V, p.mesh.F);
  double sum = 0.0;
  for (int i = 0; i < p.mesh.V.rows(); ++i) {
    const RingResidualCheck c = EvaluateRingResidual(p.mesh.V, p.mesh.F, X, i);
    sum += c.squared_norm;
    if (i % 37 != 0) continue;
    EXPECT_TRUE(c.gradient_checker_ok) << "vertex " << i << ": " << c.gradient_checker_error;
    const RingResidualCheck bad = EvaluateRingResidual(p.mesh.V, p.mesh.F, X, i, true);
    EXPECT_FALSE(bad.gradient_checker_ok) << "vertex " << i;
    EXPECT_GT(bad.gradient_checker_error, 1e3 * c.gradient_checker_error);
  }
  EXPECT_NEAR(sum, E.Value(X), 1e-12 * sum);
}

// kProjectedHessian's model of a ring. Stretched 1.25× (and perturbed), every ring's Hessian is
// semidefinite: Jᵀr is the exact gradient and JᵀJ the exact ring Hessian (both ½E_i's, by
// central differences), where Gauss–Newton's JᵀJ (the negative control: (1 − κ)² for 1 − κ on
// the rotation-orbit directions) is not. Compressed to 0.3 of its size, a ring's Hessian is
// indefinite: Jᵀr stays exact and JᵀJ is positive semidefinite.
TEST(CeresArap, ProjectedHessianRingModelHasTheExactGradientAndHessianAndStaysSemidefinite) {
  using Model = CeresArapOptions::ReducedModel;
  const DeformationProblem p = test::SmallBendProblem();
  const MatrixX3d X = test::Perturb(1.25 * p.mesh.V, 0.02, 4);
  for (int i = 0; i < p.mesh.V.rows(); i += 37) {
    const RingModelCheck m = EvaluateRingModel(p.mesh.V, p.mesh.F, X, i, Model::kProjectedHessian);
    const RingModelCheck gn = EvaluateRingModel(p.mesh.V, p.mesh.F, X, i, Model::kGaussNewton);
    // Semidefinite (its translations: eigenvalue 0), so the projection leaves it as it is.
    ASSERT_GT(m.min_hessian_eigenvalue, -1e-6) << "vertex " << i;
    EXPECT_LT(m.gradient_error, 1e-8) << "vertex " << i;
    EXPECT_LT(m.hessian_error, 1e-6) << "vertex " << i;
    EXPECT_LT(gn.gradient_error, 1e-8) << "vertex " << i;
    EXPECT_GT(gn.hessian_error, 100 * m.hessian_error) << "vertex " << i;
  }
  const MatrixX3d C = 0.3 * p.mesh.V;
  for (int i = 0; i < p.mesh.V.rows(); i += 37) {
    const RingModelCheck m = EvaluateRingModel(p.mesh.V, p.mesh.F, C, i, Model::kProjectedHessian);
    EXPECT_LT(m.min_hessian_eigenvalue, -0.1) << "vertex " << i;
    EXPECT_LT(m.gradient_error, 1e-8) << "vertex " << i;
    EXPECT_GT(m.min_model_eigenvalue, -1e-12) << "vertex " << i;
    EXPECT_GT(m.hessian_error, 0.1) << "vertex " << i;
  }
}

// LM on the reduced formulation from the plain start (no local-global warm-up) stops on the exact
// gradient and lands on Newton's minimum; the joint formulation from the same start is reported,
// not assumed, to be slower (it relies on the warm-up).
// Newton's minimum of p from its initial pose, to a relative gradient of 1e-10.
SolveReport NewtonMinimum(const DeformationProblem& p) {
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  if (!nt.ok()) {
    ADD_FAILURE() << nt.status().message();
    SolveReport failed;
    failed.status = nt.status();
    return failed;
  }
  NewtonOptions no;
  no.tolerance = 1e-10;
  MatrixX3d X = p.initial;
  SolveReport r = nt->Solve(p.targets, &X, no);
  EXPECT_TRUE(r.status.ok()) << r.status.message();
  return r;
}

// Both LM models of the reduced formulation, from the plain start (no warm-up), stop on the
// exact gradient at Newton's minimum; the projected exact Hessian needs fewer LM iterations
// than Gauss–Newton (which leaves out the rotations' curvature).
TEST(CeresArap, ReducedFormulationReachesTheNewtonMinimumFromThePlainStartWithEitherModel) {
  using Model = CeresArapOptions::ReducedModel;
  const DeformationProblem p = test::SmallBendProblem();
  Result<CeresArapSolver> cs = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(cs.ok());
  const SolveReport rn = NewtonMinimum(p);
  ASSERT_TRUE(rn.status.ok());
  int iterations[2] = {0, 0};
  for (Model model : {Model::kGaussNewton, Model::kProjectedHessian}) {
    SCOPED_TRACE(model == Model::kGaussNewton ? "Gauss-Newton" : "projected Hessian");
    MatrixX3d X = p.initial;
    CeresArapOptions o;
    o.formulation = CeresArapOptions::Formulation::kReduced;
    o.reduced_model = model;
    o.local_global_warmup = 0;
    o.max_iterations = 1000;
    o.gradient_tolerance = 1e-8;
    const SolveReport r = cs->Solve(p.targets, &X, o);
    ASSERT_TRUE(r.status.ok()) << r.status.message();
    iterations[model == Model::kProjectedHessian] = r.iterations;
    EXPECT_EQ(r.inner_iterations, 0);
    EXPECT_LE(r.relative_gradient(), 1e-8);
    // A relative gradient of 1e-8 bounds the energy gap far below 1e-7 (solver_comparison's
    // test).
    EXPECT_LT(std::abs(r.energy - rn.energy), 1e-7 * rn.energy);
    for (size_t k = 0; k < p.fixed.size(); ++k) EXPECT_EQ(X.row(p.fixed[k]), p.targets.row(k));
    // An iteration cap it cannot meet is kNoConvergence with the gradient reached.
    o.max_iterations = 2;
    MatrixX3d Y = p.initial;
    const SolveReport capped = cs->Solve(p.targets, &Y, o);
    EXPECT_EQ(capped.status.code(), StatusCode::kNoConvergence);
    EXPECT_GT(capped.relative_gradient(), 1e-8);
  }
  EXPECT_LT(iterations[1], iterations[0])
      << "LM iterations: projected " << iterations[1] << ", Gauss-Newton " << iterations[0];
}

TEST(CeresArap, InnerIterationsRefitTheRotationsAndReachTheNewtonMinimum) {
  const DeformationProblem p = test::SmallBendProblem();
  Result<CeresArapSolver> cs = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(cs.ok());
  const SolveReport rn = NewtonMinimum(p);
  ASSERT_TRUE(rn.status.ok());
  CeresArapOptions o;
  o.local_global_warmup = 0;
  o.linear = CeresArapOptions::Linear::kSparseSchur;
  o.max_iterations = 3;
  CeresArapOptions inner = o;
  inner.inner_iterations = true;
  inner.inner_iteration_tolerance = 0;
  // After the first step the LM steps start from re-fitted rotations: a lower energy after
  // three (at the first, only the rotations differ, and SolveReport::energy re-fits them anyway).
  MatrixX3d A = p.initial, B = p.initial;
  const SolveReport plain_3 = cs->Solve(p.targets, &A, o);
  const SolveReport inner_3 = cs->Solve(p.targets, &B, inner);
  EXPECT_LT(inner_3.energy, plain_3.energy);
  inner.max_iterations = 500;
  inner.function_tolerance = 0.0;  // the exact gradient decides (gradient_tolerance 1e-8)
  MatrixX3d X = p.initial;
  const SolveReport r = cs->Solve(p.targets, &X, inner);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_LE(r.relative_gradient(), 1e-8);
  EXPECT_LT(std::abs(r.energy - rn.energy), 1e-7 * rn.energy);
  for (size_t k = 0; k < p.fixed.size(); ++k) EXPECT_EQ(X.row(p.fixed[k]), p.targets.row(k));
}

// One convergence meaning for the joint formulation too: the default path's warm-up runs to the
// exact-gradient stop, so LM confirms at its first check; LM stopped by Ceres' relative cost
// change while the exact gradient is still above the threshold is not reported as converged.
TEST(CeresArap, JointFormulationIsJudgedByTheExactGradient) {
  const DeformationProblem p = test::SmallBendProblem();
  Result<CeresArapSolver> cs = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(cs.ok());
  MatrixX3d X = p.initial;
  const SolveReport d = cs->Solve(p.targets, &X, CeresArapOptions{});
  ASSERT_TRUE(d.status.ok()) << d.status.message();
  EXPECT_LE(d.relative_gradient(), 1e-8);
  EXPECT_EQ(d.iterations, 0);
  EXPECT_GT(d.inner_iterations, 0);
  CeresArapOptions o;
  o.local_global_warmup = 0;
  o.linear = CeresArapOptions::Linear::kSparseSchur;
  o.max_iterations = 500;
  o.function_tolerance = 1e-4;  // Ceres stops long before the gradient is small
  X = p.initial;
  const SolveReport r = cs->Solve(p.targets, &X, o);
  EXPECT_EQ(r.status.code(), StatusCode::kNoConvergence) << r.status.message();
  EXPECT_NE(r.status.message().find("still above"), std::string::npos) << r.status.message();
  EXPECT_GT(r.relative_gradient(), 1e-8);
  EXPECT_LT(r.iterations, 500);
}

void ExpectAllSolversAgree(const DeformationProblem& p, double rel) {
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  Result<CeresArapSolver> cs = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  ASSERT_TRUE(lg.ok() && nt.ok() && cs.ok());
  LocalGlobalOptions lo;
  lo.anderson_depth = 5;
  lo.tolerance = 1e-10;  // relative gradient
  lo.max_iterations = 50000;
  NewtonOptions no;
  no.tolerance = 1e-10;
  MatrixX3d X1 = p.initial, X2 = p.initial;
  const SolveReport r1 = lg->Solve(p.targets, &X1, lo);
  const SolveReport r2 = nt->Solve(p.targets, &X2, no);
  ASSERT_TRUE(r1.status.ok()) << r1.status.message();
  ASSERT_TRUE(r2.status.ok()) << r2.status.message();
  for (auto jac : {CeresArapOptions::Jacobian::kAnalytic, CeresArapOptions::Jacobian::kAutodiff}) {
    for (auto lin :
         {CeresArapOptions::Linear::kIterativeSchur, CeresArapOptions::Linear::kSparseSchur}) {
      MatrixX3d X = p.initial;
      CeresArapOptions co;
      co.jacobian = jac;
      co.linear = lin;
      const SolveReport r = cs->Solve(p.targets, &X, co);
      ASSERT_TRUE(r.status.ok()) << r.status.message();
      EXPECT_LT(std::abs(r.energy - r2.energy) / r2.energy, rel) << p.name;
      for (size_t k = 0; k < p.fixed.size(); ++k) EXPECT_EQ(X.row(p.fixed[k]), p.targets.row(k));
    }
  }
  EXPECT_LT(std::abs(r1.energy - r2.energy) / r2.energy, rel) << p.name;
}

TEST(CeresArap, AgreesWithLocalGlobalAndNewtonOnTheBentTube) {
  ExpectAllSolversAgree(BentTubeProblem(), 1e-6);
}

TEST(CeresArap, AgreesWithLocalGlobalAndNewtonOnARealMesh) {
  Result<Mesh> m = ReadMesh(test::CgalMesh("elephant.off"));
  ASSERT_TRUE(m.ok()) << m.status().message();
  // Hold the vertices of the lowest 15% in place and lift and turn the top 15% (a bend).
  DeformationProblem p;
  p.name = "elephant";
  p.mesh = *m;
  const double lo = m->V.col(1).minCoeff(), hi = m->V.col(1).maxCoeff();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::RowVector3d> t;
  for (int i = 0; i < m->V.rows(); ++i) {
    const double y = (m->V(i, 1) - lo) / (hi - lo);
    if (y < 0.15 || y > 0.85) {
      p.fixed.push_back(i);
      t.push_back(y < 0.15 ? Eigen::RowVector3d(m->V.row(i))
                           : Eigen::RowVector3d(m->V.row(i) * R.transpose()));
    }
  }
  p.targets.resize(t.size(), 3);
  for (size_t k = 0; k < t.size(); ++k) p.targets.row(k) = t[k];
  p.initial = p.mesh.V;
  for (size_t k = 0; k < p.fixed.size(); ++k) p.initial.row(p.fixed[k]) = p.targets.row(k);
  ExpectAllSolversAgree(p, 1e-6);
}

TEST(CeresArap, ProximalFormMatchesTheProximalOptimality) {
  // At the minimiser of ‖X − A‖² + μE, 2(X − A) + μ∇E(X) = 0.
  const Mesh m = CubeSphereMesh(5);
  Result<CeresArapSolver> cs = CeresArapSolver::Create(m.V, m.F, {});
  ASSERT_TRUE(cs.ok());
  const MatrixX3d A = test::Perturb(m.V, 0.02, 9);
  MatrixX3d X = A;
  CeresArapOptions o;
  o.function_tolerance = 1e-15;
  o.max_iterations = 500;
  const double mu = 3.0;
  const SolveReport r = cs->SolveProximal(A, mu, &X, o);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  MatrixX3d g;
  cs->energy().Gradient(X, &g);
  const MatrixX3d opt = 2.0 * (X - A) + mu * g;
  EXPECT_LT(opt.norm(), 1e-6 * (2.0 * (A - m.V)).norm());
  EXPECT_LT(r.energy, cs->energy().Value(A));
}

TEST(CeresArap, FreeFormRelaxesToAZeroEnergyShape) {
  // No fixed vertex: the rigid-motion gauge is free, LM's damping handles the null space.
  const Mesh m = TubeMesh(8, 10, 1.0, 3.0);
  Result<CeresArapSolver> cs = CeresArapSolver::Create(m.V, m.F, {});
  ASSERT_TRUE(cs.ok());
  MatrixX3d X = test::Perturb(m.V, 0.02, 5);
  const double before = cs->energy().RelativeValue(X);
  CeresArapOptions o;
  o.local_global_warmup = 0;  // Ceres alone
  o.max_iterations = 200;
  o.function_tolerance = 1e-14;
  const SolveReport r = cs->Solve(MatrixX3d(0, 3), &X, o);
  ASSERT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_LT(r.relative_energy, 1e-6 * before);
  EXPECT_TRUE(X.allFinite());
}

TEST(CeresArapBadInput, NegativeWeightsAreRejected) {
  Mesh m = GridMesh(4, 4);
  m.V = test::Perturb(m.V, 0.08, 12);
  Result<CeresArapSolver> cs = CeresArapSolver::Create(m.V, m.F, {0}, WeightType::kCotangent);
  ASSERT_FALSE(cs.ok());
  EXPECT_NE(cs.status().message().find("negative"), std::string::npos);
}

TEST(CeresArapBadInput, WrongSizes) {
  const Mesh m = GridMesh(3, 3);
  Result<CeresArapSolver> cs = CeresArapSolver::Create(m.V, m.F, {0});
  ASSERT_TRUE(cs.ok());
  MatrixX3d X(3, 3);
  EXPECT_EQ(cs->Solve(MatrixX3d::Zero(1, 3), &X).status.code(), StatusCode::kInvalidArgument);
  MatrixX3d Y = m.V;
  EXPECT_EQ(cs->Solve(MatrixX3d::Zero(2, 3), &Y).status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(cs->SolveProximal(m.V, -1.0, &Y).status.code(), StatusCode::kInvalidArgument);
}

TEST(CeresArapBadInput, OptionsOutOfRangeAreRejectedBeforeCeresSeesThem) {
  const Mesh m = GridMesh(3, 3);
  Result<CeresArapSolver> cs = CeresArapSolver::Create(m.V, m.F, {0});
  ASSERT_TRUE(cs.ok());
  const std::pair<void (*)(CeresArapOptions*), const char*> cases[] = {
      {[](CeresArapOptions* o) { o->max_iterations = -1; }, "max_iterations must be >= 0"},
      {[](CeresArapOptions* o) { o->local_global_warmup = -5; }, "local_global_warmup"},
      {[](CeresArapOptions* o) { o->gradient_tolerance = -1; }, "gradient_tolerance"},
      {[](CeresArapOptions* o) { o->function_tolerance = NAN; }, "function_tolerance"},
      {[](CeresArapOptions* o) { o->inner_iteration_tolerance = -1; }, "inner_iteration_tolerance"},
      {[](CeresArapOptions* o) { o->threads = 100000; }, "threads = 100000: must be in"},
  };
  for (const auto& [mutate, what] : cases) {
    CeresArapOptions o;
    mutate(&o);
    MatrixX3d X = m.V;
    const SolveReport r = cs->Solve(m.V.topRows(1), &X, o);
    EXPECT_EQ(r.status.code(), StatusCode::kInvalidArgument) << what;
    EXPECT_NE(r.status.message().find(what), std::string::npos) << r.status.message();
    MatrixX3d Y = m.V;
    EXPECT_EQ(cs->SolveProximal(m.V, 1.0, &Y, o).status.code(), StatusCode::kInvalidArgument)
        << what;
  }
}

}  // namespace
}  // namespace glass
