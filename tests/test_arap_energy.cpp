#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <random>

#include "io/mesh_io.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "test_util.h"

namespace glass {
namespace {

struct Case {
  std::string name;
  Mesh mesh;
};

// Small generated meshes: open flat grid (rank-2 covariances at rest), closed sphere, open tube.
std::vector<Case> SmallMeshes() {
  return {
      {"grid", GridMesh(4, 3)}, {"sphere", CubeSphereMesh(3)}, {"tube", TubeMesh(6, 8, 1.0, 3.0)}};
}

Eigen::Matrix3d Cross(const Eigen::Vector3d& v) {
  Eigen::Matrix3d M;
  M << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return M;
}

MatrixX3d FlatToPose(const Eigen::VectorXd& x) {
  MatrixX3d X(x.size() / 3, 3);
  for (Eigen::Index i = 0; i < X.rows(); ++i) X.row(i) = x.segment<3>(3 * i).transpose();
  return X;
}

Eigen::VectorXd PoseToFlat(const MatrixX3d& X) {
  Eigen::VectorXd x(3 * X.rows());
  for (Eigen::Index i = 0; i < X.rows(); ++i) x.segment<3>(3 * i) = X.row(i).transpose();
  return x;
}

// Central differences of E and ∇E with step h: error O(h²) + O(ε/h).
void CheckDerivatives(const ArapEnergy& E, const MatrixX3d& X, double h, double gtol, double htol,
                      bool full_hessian, const std::string& what) {
  MatrixX3d g;
  E.Gradient(X, &g);
  const Eigen::VectorXd gx = PoseToFlat(g);
  const Eigen::VectorXd x = PoseToFlat(X);
  const int n = static_cast<int>(x.size());
  const Eigen::SparseMatrix<double> H = E.Hessian(X);
  ASSERT_EQ(H.rows(), n);
  // Gradient: every coordinate (or a sample of 300 on big meshes).
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> pick(0, n - 1);
  const int ng = std::min(n, 300);
  double gerr = 0;
  for (int t = 0; t < ng; ++t) {
    const int k = n <= 300 ? t : pick(rng);
    Eigen::VectorXd xp = x, xm = x;
    xp(k) += h;
    xm(k) -= h;
    const double fd = (E.Value(FlatToPose(xp)) - E.Value(FlatToPose(xm))) / (2 * h);
    gerr = std::max(gerr, std::abs(fd - gx(k)));
  }
  EXPECT_LT(gerr, gtol * gx.cwiseAbs().maxCoeff()) << what << ": gradient vs finite differences";
  // Hessian: columns (all, or a sample) and random directions, from differences of ∇E.
  auto grad_at = [&](const Eigen::VectorXd& y) {
    MatrixX3d gy;
    E.Gradient(FlatToPose(y), &gy);
    return PoseToFlat(gy);
  };
  const double hmax = Eigen::MatrixXd(H).cwiseAbs().maxCoeff();
  double herr = 0;
  const int nc = full_hessian ? n : 30;
  for (int t = 0; t < nc; ++t) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
    if (full_hessian || t < 15) {
      d(full_hessian ? t : pick(rng)) = 1.0;
    } else {
      std::normal_distribution<double> nd(0, 1);
      for (int k = 0; k < n; ++k) d(k) = nd(rng);
      d /= d.norm();
    }
    const Eigen::VectorXd fd = (grad_at(x + h * d) - grad_at(x - h * d)) / (2 * h);
    herr = std::max(herr, (fd - H * d).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(herr, htol * hmax) << what << ": Hessian vs finite differences";
}

TEST(ArapEnergy, DerivativesMatchFiniteDifferencesOnGeneratedMeshes) {
  for (const Case& c : SmallMeshes()) {
    for (WeightType w : {WeightType::kCotangentClamped, WeightType::kCotangent,
                         WeightType::kUniform, WeightType::kMeanValue}) {
      const ArapEnergy E(c.mesh.V, c.mesh.F, w);
      // A genuinely non-rest pose: random rotation-ish bend plus noise.
      const MatrixX3d X = test::Perturb(c.mesh.V, 0.08, 17);
      CheckDerivatives(E, X, 1e-5, 1e-7, 1e-6, true, c.name + "/" + WeightTypeName(w));
    }
  }
}

TEST(ArapEnergy, DerivativesMatchFiniteDifferencesOnRealMesh) {
  Result<Mesh> m = ReadMesh(test::CgalMesh("elephant.off"));
  ASSERT_TRUE(m.ok()) << m.status().message();
  const ArapEnergy E(m->V, m->F);
  const double scale = BoundingBoxDiagonal(m->V);
  const MatrixX3d X = test::Perturb(m->V, 0.002 * scale, 5);
  CheckDerivatives(E, X, 1e-6 * scale, 1e-6, 1e-5, false, "elephant");
}

TEST(ArapEnergy, ZeroAtRestAndInvariantUnderRigidMotion) {
  std::mt19937 rng(8);
  for (const Case& c : SmallMeshes()) {
    const ArapEnergy E(c.mesh.V, c.mesh.F);
    EXPECT_LT(E.Value(c.mesh.V), 1e-26 * E.rest_norm()) << c.name;
    const Eigen::Matrix3d Q =
        Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
    const Eigen::RowVector3d t(3, -1, 2);
    EXPECT_LT(E.Value((c.mesh.V * Q.transpose()).rowwise() + t), 1e-26 * E.rest_norm()) << c.name;
    const MatrixX3d X = test::Perturb(c.mesh.V, 0.1, 21);
    const double e = E.Value(X);
    const double moved = E.Value((X * Q.transpose()).rowwise() + t);
    EXPECT_NEAR(moved, e, 1e-13 * e) << c.name;
    // Rigid motion of the REST pose also leaves E unchanged.
    const ArapEnergy E2((c.mesh.V * Q.transpose()).rowwise() + t, c.mesh.F);
    EXPECT_NEAR(E2.Value(X), e, 1e-12 * e) << c.name;
  }
}

TEST(ArapEnergy, RelativeEnergyIsScaleFree) {
  const Mesh m = CubeSphereMesh(3);
  const MatrixX3d X = test::Perturb(m.V, 0.05, 2);
  const ArapEnergy E(m.V, m.F), E7(7.0 * m.V, m.F);
  EXPECT_NEAR(E7.RelativeValue(7.0 * X), E.RelativeValue(X), 1e-13 * E.RelativeValue(X));
  EXPECT_NEAR(E7.Value(7.0 * X), 49.0 * E.Value(X), 1e-12 * E7.Value(7.0 * X));
  double rel = 0;
  EXPECT_NEAR(ArapEnergyValue(m.V, m.F, X, &rel), E.Value(X), 1e-15 * E.Value(X));
  EXPECT_DOUBLE_EQ(rel, E.RelativeValue(X));
}

TEST(ArapEnergy, RestHessianOfClosedMeshHasExactlySixNullDirections) {
  const Mesh m = CubeSphereMesh(4);
  const ArapEnergy E(m.V, m.F);
  const Eigen::MatrixXd H(E.Hessian(m.V));
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  const Eigen::VectorXd ev = eig.eigenvalues();
  const double top = ev.maxCoeff();
  for (int k = 0; k < 6; ++k) EXPECT_LT(std::abs(ev(k)), 1e-12 * top) << "eigenvalue " << k;
  EXPECT_GT(ev(6), 1e-4 * top);
}

// Independent construction of 2 (L − B C⁻¹ Bᵀ): the quadratic form of E(V + U, R = exp[θ]) at the
// rest pose, Σ_i Σ_j w_ij ‖u_i − u_j + [v_ij]× θ_i‖², with the rotations θ eliminated.
Eigen::MatrixXd ClosedFormRestHessian(const ArapEnergy& E) {
  const MeshTopology& t = E.topology();
  const int n = t.num_vertices;
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(3 * n, 3 * n), B = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  Eigen::MatrixXd Cinv = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (int k = t.ring_offsets[i]; k < t.ring_offsets[i + 1]; ++k) {
      const int j = t.ring[k];
      const double w = E.slot_weight()[k];
      const Eigen::Vector3d v = E.slot_rest().row(k).transpose();
      const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
      L.block<3, 3>(3 * i, 3 * i) += w * I;
      L.block<3, 3>(3 * j, 3 * j) += w * I;
      L.block<3, 3>(3 * i, 3 * j) -= w * I;
      L.block<3, 3>(3 * j, 3 * i) -= w * I;
      B.block<3, 3>(3 * i, 3 * i) += w * Cross(v);
      B.block<3, 3>(3 * j, 3 * i) -= w * Cross(v);
      C += w * (v.squaredNorm() * I - v * v.transpose());
    }
    Cinv.block<3, 3>(3 * i, 3 * i) = C.inverse();
  }
  return 2.0 * (L - B * Cinv * B.transpose());
}

TEST(ArapEnergy, RestHessianEqualsArapRegClosedFormTimesTwo) {
  for (const Case& c :
       {Case{"sphere", CubeSphereMesh(3)}, Case{"tube", TubeMesh(5, 7, 1.0, 2.0)}}) {
    for (WeightType w :
         {WeightType::kCotangentClamped, WeightType::kUniform, WeightType::kMeanValue}) {
      const ArapEnergy E(c.mesh.V, c.mesh.F, w);
      const Eigen::MatrixXd H(E.Hessian(c.mesh.V));
      const Eigen::MatrixXd Q = ClosedFormRestHessian(E);
      EXPECT_LT((H - Q).cwiseAbs().maxCoeff(), 1e-11 * Q.cwiseAbs().maxCoeff())
          << c.name << "/" << WeightTypeName(w);
    }
  }
}

TEST(ArapEnergy, HessianIsSymmetric) {
  const Mesh m = CubeSphereMesh(3);
  const ArapEnergy E(m.V, m.F);
  const Eigen::MatrixXd H(E.Hessian(test::Perturb(m.V, 0.2, 4)));
  EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-12 * H.cwiseAbs().maxCoeff());
}

TEST(ArapEnergy, PsdProjectionIsPsdAndExactWherePossible) {
  const Mesh m = CubeSphereMesh(3);
  const ArapEnergy E(m.V, m.F);
  ArapHessianOptions psd;
  psd.psd = PsdMode::kClamp;
  // Far from rest: the exact Hessian is indefinite, the projected one is PSD.
  const MatrixX3d X = test::Perturb(m.V, 0.4, 6);
  const Eigen::MatrixXd H(E.Hessian(X)), P(E.Hessian(X, psd));
  const double scale = H.cwiseAbs().maxCoeff();
  EXPECT_LT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues().minCoeff(),
            -1e-3 * scale);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(),
            -1e-12 * scale);
  // At rest every per-vertex term is at its minimum, hence PSD: projection changes nothing.
  const Eigen::MatrixXd H0(E.Hessian(m.V)), P0(E.Hessian(m.V, psd));
  EXPECT_LT((H0 - P0).cwiseAbs().maxCoeff(), 1e-12 * H0.cwiseAbs().maxCoeff());
}

TEST(ArapEnergy, PsdProjectionWithNegativeWeightsUsesDenseFallback) {
  // Raw cotangents of an obtuse mesh are negative somewhere; the projection must still be PSD.
  Mesh m = GridMesh(4, 4);
  m.V = test::Perturb(m.V, 0.08, 12);
  const ArapEnergy E(m.V, m.F, WeightType::kCotangent);
  bool negative = false;
  for (double w : E.slot_weight()) negative |= w < 0;
  ASSERT_TRUE(negative) << "test mesh should have a negative raw cotangent weight";
  ArapHessianOptions psd;
  psd.psd = PsdMode::kClamp;
  const Eigen::MatrixXd P(E.Hessian(test::Perturb(m.V, 0.1, 2), psd));
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(P).eigenvalues().minCoeff(),
            -1e-12 * P.cwiseAbs().maxCoeff());
}

TEST(ArapEnergy, WarmStartedRotationsEqualColdOnes) {
  const Mesh m = TubeMesh(10, 12, 1.0, 4.0);
  const ArapEnergy E(m.V, m.F);
  const MatrixX3d X1 = test::Perturb(m.V, 0.05, 1), X2 = test::Perturb(m.V, 0.05, 2);
  ArapEnergy::Rotations cold, warm;
  E.FitRotations(X2, &cold);
  E.FitRotations(X1, &warm);
  E.FitRotations(X2, &warm, /*warm_start=*/true);
  for (size_t i = 0; i < cold.size(); ++i) EXPECT_LT((cold[i] - warm[i]).norm(), 1e-13);
  ArapEnergy::Rotations R;
  const double e = E.Value(X2, &R);
  EXPECT_NEAR(E.EnergyWithRotations(X2, R), e, 1e-15 * e);
  EXPECT_NEAR(E.EnergyWithRotations(X2, cold), e, 1e-14 * e);
}

// One equilateral triangle of side a, stretched uniformly by 1 + ε: every rotation is I, each
// corner's two edges carry w = tan(30°)/(s·a) on a scaled length s·a, s = 1/diagonal = 2/(a√7), so
// Σ_i Σ_j w_ij ‖s e_ij‖² = 6 s a/√3 = 4√3/√7 and E_paper = ε² · 4√3/(3√7) = ε² · 4/√21 for any a.
TEST(PaperArapEnergy, MatchesHandComputedValueOnOneTriangle) {
  for (double a : {1.0, 2.5}) {
    MatrixX3d V(3, 3);
    V << 0, 0, 0, a, 0, 0, 0.5 * a, 0.5 * std::sqrt(3.0) * a, 0;
    MatrixX3i F(1, 3);
    F << 0, 1, 2;
    const double eps = 0.1;
    const double expected = eps * eps * 4.0 / std::sqrt(21.0);
    EXPECT_NEAR(PaperArapEnergy(V, F, (1.0 + eps) * V), expected, 1e-15) << a;
    EXPECT_NEAR(PaperEnergyScale(V, F), 4.0 / std::sqrt(21.0), 1e-15) << a;
    // A rigid motion costs nothing; glass's relative energy of the stretch is ε².
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
    EXPECT_NEAR(PaperArapEnergy(V, F, V * R.transpose()), 0.0, 1e-28);
    double relative = 0;
    ArapEnergyValue(V, F, (1.0 + eps) * V, &relative);
    EXPECT_NEAR(relative, eps * eps, 1e-15);
  }
}

// The mean over vertices makes E_paper shrink with the edge length: on the same smooth bulge, a
// sphere refined 4× in edge count per side gives about a quarter... stated loosely, the value
// falls with resolution while glass's relative energy stays put.
TEST(PaperArapEnergy, FallsWithResolutionWhileTheRelativeEnergyDoesNot) {
  std::vector<double> paper, relative;
  for (int n : {4, 16}) {
    const Mesh m = CubeSphereMesh(n);
    MatrixX3d X = m.V;
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      X.row(i) *= 1.0 + 0.05 * std::max(0.0, m.V(i, 2) / m.V.row(i).norm());
    paper.push_back(PaperArapEnergy(m.V, m.F, X));
    double r = 0;
    ArapEnergyValue(m.V, m.F, X, &r);
    relative.push_back(r);
  }
  EXPECT_LT(paper[1], 0.5 * paper[0]);
  EXPECT_NEAR(relative[1], relative[0], 0.5 * relative[0]);
}

}  // namespace
}  // namespace glass
