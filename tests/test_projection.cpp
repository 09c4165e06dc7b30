#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "io/dataset.h"
#include "io/mesh_io.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "solvers/projection.h"
#include "test_util.h"

namespace glass {
namespace {

// A smooth, non-isometric perturbation: bulge along the normal-ish radial direction.
MatrixX3d SmoothBulge(const MatrixX3d& V, double amount) {
  const Eigen::RowVector3d c = V.colwise().mean();
  MatrixX3d X = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::RowVector3d d = V.row(i) - c;
    X.row(i) += amount * std::sin(3.0 * d(0) / d.norm()) * d;
  }
  return X;
}

void CheckProjection(const MatrixX3d& W, const MatrixX3i& F, const MatrixX3d& C, double reject) {
  std::vector<MatrixX3d> results;
  for (ProjectionSolver s :
       {ProjectionSolver::kLocalGlobal, ProjectionSolver::kNewton, ProjectionSolver::kCeres}) {
    ProjectionOptions o;
    o.solver = s;
    o.reject_threshold = reject;
    MatrixX3d X;
    const ProjectionReport r = ProjectShape(W, F, C, &X, o);
    ASSERT_EQ(r.outcome, ProjectionOutcome::kProjected)
        << ProjectionSolverName(s) << ": " << r.status.message();
    EXPECT_TRUE(r.status.ok()) << r.status.message();
    const double e = ArapEnergy(W, F).RelativeValue(X);
    EXPECT_NEAR(e, 1e-5, 1e-7) << ProjectionSolverName(s);  // E_rel = τ within 1%
    EXPECT_LE(e, 1e-5) << ProjectionSolverName(s);
    EXPECT_DOUBLE_EQ(r.energy_after, e);
    EXPECT_LT((X - C).norm(), (W - C).norm()) << "X must be strictly closer to W* than W is";
    EXPECT_DOUBLE_EQ(r.distance_to_candidate, (X - C).norm());
    EXPECT_GT(r.energy_before, 1e-5);
    results.push_back(X);
  }
  const double diag = BoundingBoxDiagonal(W);
  for (size_t k = 1; k < results.size(); ++k)
    EXPECT_LT((results[k] - results[0]).rowwise().norm().maxCoeff(), 1e-4 * diag) << "solver " << k;
}

TEST(Projection, SmoothPerturbationOfAGeneratedMesh) {
  const Mesh m = CubeSphereMesh(8);
  CheckProjection(m.V, m.F, SmoothBulge(m.V, 0.02), 1e-3);
}

TEST(Projection, RealPoseOntoAnotherPose) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent";
  Result<Dataset> ds = LoadDataset(dir + "/cactus");
  ASSERT_TRUE(ds.ok()) << ds.status().message();
  // cactus1 is a bend of cactus0 far above the reject threshold: disable it for this test.
  CheckProjection(ds->poses[0], ds->F, ds->poses[1], 1.0);
}

TEST(Projection, FeasibleCandidateIsReturnedUnchanged) {
  const Mesh m = CubeSphereMesh(5);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const MatrixX3d C =
      (m.V * R.transpose()).rowwise() + Eigen::RowVector3d(1, 2, 3);  // rigid: E = 0
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(m.V, m.F, C, &X);
  EXPECT_EQ(r.outcome, ProjectionOutcome::kAlreadyFeasible);
  EXPECT_EQ(X, C);
  EXPECT_EQ(r.distance_to_candidate, 0.0);
}

TEST(Projection, HighEnergyCandidateIsRejected) {
  const Mesh m = CubeSphereMesh(5);
  const MatrixX3d C = SmoothBulge(m.V, 0.3);
  ASSERT_GT(ArapEnergy(m.V, m.F).RelativeValue(C), 1e-3);
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(m.V, m.F, C, &X);
  EXPECT_EQ(r.outcome, ProjectionOutcome::kRejected);
  EXPECT_EQ(X, C);
  EXPECT_EQ(r.search_steps, 0);
}

TEST(Projection, SolverNames) {
  for (ProjectionSolver s :
       {ProjectionSolver::kLocalGlobal, ProjectionSolver::kNewton, ProjectionSolver::kCeres})
    EXPECT_EQ(*ProjectionSolverFromName(ProjectionSolverName(s)), s);
  EXPECT_FALSE(ProjectionSolverFromName("adam").ok());
}

// A mirror image lies in another basin of the ARAP energy: however strongly the energy is
// weighted, the inner minimiser stops at an inverted local minimum above τ. The search must say
// so (it used to raise μ until I + μA broke the Cholesky factorisation).
TEST(ProjectionBadInput, MirrorImageFailsWithTheBasinMessage) {
  const Mesh m = CubeSphereMesh(4);
  MatrixX3d C = m.V;
  C.col(0) *= -1.0;
  ProjectionOptions o;
  o.reject_threshold = 1e9;
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(m.V, m.F, C, &X, o);
  EXPECT_EQ(r.outcome, ProjectionOutcome::kFailed);
  EXPECT_EQ(r.status.code(), StatusCode::kNoConvergence);
  EXPECT_NE(r.status.message().find("another basin"), std::string::npos) << r.status.message();
  EXPECT_EQ(X, C);  // nothing half-done is handed back
  EXPECT_GT(r.energy_before, 1e-2);
}

// A τ below what round-off allows (the energy bottoms out at μ_max many orders below the
// candidate's) is said to be that, not a basin: the same search stops, with its own message.
TEST(ProjectionBadInput, ToleranceBelowTheRoundOffFloorIsNotCalledABasin) {
  const Mesh m = CubeSphereMesh(4);
  const MatrixX3d C = test::Perturb(m.V, 0.003, 5);
  ProjectionOptions o;
  o.tolerance = 1e-30;
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(m.V, m.F, C, &X, o);
  ASSERT_GT(r.energy_before, o.tolerance);
  ASSERT_LT(r.energy_before, o.reject_threshold);
  EXPECT_EQ(r.outcome, ProjectionOutcome::kFailed);
  EXPECT_EQ(r.status.code(), StatusCode::kNoConvergence);
  EXPECT_NE(r.status.message().find("τ lies below what round-off lets this mesh reach"),
            std::string::npos)
      << r.status.message();
  EXPECT_EQ(r.status.message().find("another basin"), std::string::npos) << r.status.message();
  EXPECT_EQ(X, C);
}

// The cap on μ is scale-free, the search's start is not (μ₀ = #V / Σw‖v‖²): on a mesh 1e-6 the
// size, the start is clamped to the cap and an ordinary candidate still projects to τ.
TEST(Projection, TinyMeshStillProjects) {
  const Mesh m = CubeSphereMesh(4);
  const MatrixX3d W = 1e-6 * m.V, C = 1e-6 * SmoothBulge(m.V, 0.02);
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(W, m.F, C, &X);
  ASSERT_EQ(r.outcome, ProjectionOutcome::kProjected) << r.status.message();
  EXPECT_NEAR(ArapEnergy(W, m.F).RelativeValue(X), 1e-5, 1e-7);
}

// One local-global iteration per weight never converges, so every inner solve is finished by
// Newton from that iterate: the same projection as the Newton solver's.
TEST(Projection, InnerSolveAtItsCapIsFinishedByNewton) {
  const Mesh m = CubeSphereMesh(4);
  const MatrixX3d C = SmoothBulge(m.V, 0.02);
  ProjectionOptions o;
  o.inner_max_iterations = 1;
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(m.V, m.F, C, &X, o);
  ASSERT_EQ(r.outcome, ProjectionOutcome::kProjected) << r.status.message();
  EXPECT_TRUE(r.status.ok()) << r.status.message();
  EXPECT_LE(ArapEnergy(m.V, m.F).RelativeValue(X), o.tolerance);
  EXPECT_GT(r.solver_iterations, r.search_steps) << "Newton's iterations are counted";
  ProjectionOptions newton;
  newton.solver = ProjectionSolver::kNewton;
  MatrixX3d Y;
  ASSERT_EQ(ProjectShape(m.V, m.F, C, &Y, newton).outcome, ProjectionOutcome::kProjected);
  EXPECT_LT((X - Y).rowwise().norm().maxCoeff(), 1e-4 * BoundingBoxDiagonal(m.V));
}

// Without the Newton fallback, an inner solve that stops at its iteration cap fails the
// projection, saying at which weight.
TEST(ProjectionBadInput, InnerSolveAtItsCapFailsNamingTheWeight) {
  const Mesh m = CubeSphereMesh(4);
  ProjectionOptions o;
  o.inner_max_iterations = 1;
  o.newton_fallback = false;
  MatrixX3d X;
  const MatrixX3d C = SmoothBulge(m.V, 0.02);
  const ProjectionReport r = ProjectShape(m.V, m.F, C, &X, o);
  EXPECT_EQ(r.outcome, ProjectionOutcome::kFailed);
  EXPECT_EQ(r.status.code(), StatusCode::kNoConvergence);
  EXPECT_NE(r.status.message().find("did not converge (μ = "), std::string::npos)
      << r.status.message();
  EXPECT_EQ(X, C);
}

TEST(ProjectionBadInput, CandidateSizeMismatch) {
  const Mesh m = CubeSphereMesh(3);
  MatrixX3d X;
  const ProjectionReport r = ProjectShape(m.V, m.F, MatrixX3d::Zero(5, 3), &X);
  EXPECT_EQ(r.outcome, ProjectionOutcome::kFailed);
  EXPECT_EQ(r.status.code(), StatusCode::kInvalidArgument);
}

TEST(ProjectionBadInput, BadTolerances) {
  const Mesh m = CubeSphereMesh(3);
  ProjectionOptions o;
  o.tolerance = 1e-2;
  o.reject_threshold = 1e-3;
  EXPECT_FALSE(ArapProjector::Create(m.V, m.F, o).ok());
}

}  // namespace
}  // namespace glass
