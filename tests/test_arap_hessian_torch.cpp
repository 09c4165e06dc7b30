#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "io/mesh_io.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "test_util.h"
#include "vae/arap_hessian_torch.h"

namespace glass {
namespace {

torch::Tensor ToTorch(const MatrixX3d& V) {
  return torch::from_blob(const_cast<double*>(V.data()), {V.rows(), 3}, torch::kDouble).clone();
}

// Compares H·U from torch with the foundation's sparse exact Hessian at the rest pose.
void ExpectMatchesExactHessian(const Mesh& m, WeightType w, const std::string& what) {
  torch::manual_seed(3);
  const int n = static_cast<int>(m.V.rows());
  const TorchArapHessian th(m.F, n, w);
  const torch::Tensor X = ToTorch(m.V);
  const torch::Tensor U = torch::randn({n, 3, 4}, torch::kDouble);
  const torch::Tensor HU = th.Apply(X, U).contiguous();
  const Eigen::SparseMatrix<double> H = ArapEnergy(m.V, m.F, w).Hessian(m.V);
  double err = 0, scale = 0;
  for (int k = 0; k < 4; ++k) {
    const torch::Tensor u = U.select(2, k).contiguous(), hu = HU.select(2, k).contiguous();
    const Eigen::Map<const Eigen::VectorXd> uv(u.data_ptr<double>(), 3 * n),
        huv(hu.data_ptr<double>(), 3 * n);
    const Eigen::VectorXd ref = H * uv;
    err = std::max(err, (huv - ref).cwiseAbs().maxCoeff());
    scale = std::max(scale, ref.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(err, 1e-11 * scale) << what;
}

TEST(TorchArapHessian, EqualsTheExactSparseHessianOnARealMesh) {
  Result<Mesh> m = ReadMesh(test::CgalMesh("elephant.off"));
  ASSERT_TRUE(m.ok()) << m.status().message();
  ExpectMatchesExactHessian(*m, WeightType::kCotangentClamped, "elephant/cotan");
}

TEST(TorchArapHessian, EqualsTheExactSparseHessianForEveryWeightType) {
  const Mesh m{test::Perturb(CubeSphereMesh(5).V, 0.02, 4), CubeSphereMesh(5).F};
  for (WeightType w : {WeightType::kCotangentClamped, WeightType::kCotangent, WeightType::kUniform,
                       WeightType::kMeanValue})
    ExpectMatchesExactHessian(m, w, WeightTypeName(w));
}

TEST(TorchArapHessian, LatentHessianIsSymmetricPsd) {
  torch::manual_seed(7);
  const Mesh m = CubeSphereMesh(4);
  const TorchArapHessian th(m.F, static_cast<int>(m.V.rows()));
  const torch::Tensor J = torch::randn({m.V.rows(), 3, 8}, torch::kDouble);
  const torch::Tensor Hbar = th.LatentHessian(ToTorch(m.V), J);
  ASSERT_EQ(Hbar.size(0), 8);
  EXPECT_LT((Hbar - Hbar.t()).abs().max().item<double>(), 1e-12 * Hbar.abs().max().item<double>());
  const torch::Tensor ev = torch::linalg_eigvalsh(Hbar);
  EXPECT_GT(ev.min().item<double>(), -1e-10 * ev.max().item<double>());
  // A rigid motion field lies in H's null space: J = translation gives H̄ = 0.
  const torch::Tensor T = torch::zeros({m.V.rows(), 3, 1}, torch::kDouble);
  T.select(1, 0).fill_(1.0);
  EXPECT_LT(th.LatentHessian(ToTorch(m.V), T).abs().item<double>(), 1e-10);
}

// A right triangle: the right angle at b gives edge (a, d) a cotangent weight of exactly 0, so a
// and d each keep one positive edge and their C_i are exactly singular. The exact product is then
// 0·∞ (NaN, the control); LatentHessian falls back to its damped limit, which equals Jᵀ H J with
// the exact sparse Hessian (whose rotation terms floor the singular pairs).
TEST(TorchArapHessian, LatentHessianIsFiniteWhereARingsMatrixIsSingular) {
  torch::manual_seed(11);
  Mesh m;
  m.V.resize(3, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  const TorchArapHessian th(m.F, 3);
  const torch::Tensor X = ToTorch(m.V), J = torch::randn({3, 3, 4}, torch::kDouble);
  EXPECT_FALSE(torch::isfinite(th.Apply(X, J)).all().item<bool>());
  const torch::Tensor Hbar = th.LatentHessian(X, J);
  ASSERT_TRUE(torch::isfinite(Hbar).all().item<bool>());
  const Eigen::MatrixXd H = Eigen::MatrixXd(ArapEnergy(m.V, m.F).Hessian(m.V));
  Eigen::MatrixXd Jm(9, 4);
  const torch::Tensor Jc = J.contiguous();
  for (int r = 0; r < 9; ++r)
    for (int k = 0; k < 4; ++k) Jm(r, k) = Jc.data_ptr<double>()[4 * r + k];
  const Eigen::MatrixXd ref = Jm.transpose() * H * Jm;
  const torch::Tensor Hc = Hbar.contiguous();
  double err = 0;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k)
      err = std::max(err, std::abs(Hc.data_ptr<double>()[4 * i + k] - ref(i, k)));
  EXPECT_LT(err, 1e-6 * ref.cwiseAbs().maxCoeff()) << ref;
}

// A vertex in no face (an unreferenced vertex of a mesh file) has C_i = 0 and B_i = 0: its rotation
// term is exactly 0, so H's rows and columns for it are 0 and every product stays finite, in
// double and float, damped or not, with a finite gradient to the pose (the adjugate alone gave
// 0·∞ = NaN, which stopped training with a "non-finite ARAPReg loss").
TEST(TorchArapHessian, AVertexInNoFaceHasZeroRowsAndEveryProductStaysFinite) {
  torch::manual_seed(13);
  const Mesh sphere = CubeSphereMesh(4);
  const int n0 = static_cast<int>(sphere.V.rows());
  Mesh m{MatrixX3d(n0 + 1, 3), sphere.F};
  m.V << test::Perturb(sphere.V, 0.02, 6), 0.1, 0.2, 0.3;
  const int n = n0 + 1;
  for (WeightType w : {WeightType::kCotangentClamped, WeightType::kMeanValue})
    ExpectMatchesExactHessian(m, w, std::string("isolated vertex/") + WeightTypeName(w));
  const torch::Tensor X = ToTorch(m.V);
  for (double damping : {0.0, 1e-3}) {
    const TorchArapHessian th(m.F, n, WeightType::kCotangentClamped, damping);
    const torch::Tensor U = torch::randn({n, 3, 3}, torch::kDouble);
    const torch::Tensor HU = th.Apply(X, U);
    ASSERT_TRUE(torch::isfinite(HU).all().item<bool>()) << "damping " << damping;
    EXPECT_EQ(HU[n0].abs().max().item<double>(), 0.0);
    EXPECT_LT((th.ApplyConstantPose(X, U) - HU).abs().max().item<double>(),
              1e-12 * HU.abs().max().item<double>());
    const torch::Tensor f = th.ApplyConstantPose(X.to(torch::kFloat), U.to(torch::kFloat));
    EXPECT_TRUE(torch::isfinite(f).all().item<bool>()) << "float, damping " << damping;
    const torch::Tensor Xg = X.clone().requires_grad_(true);
    const torch::Tensor trace = (U * th.Apply(Xg, U)).sum();
    const torch::Tensor grad = torch::autograd::grad({trace}, {Xg})[0];
    EXPECT_TRUE(torch::isfinite(grad).all().item<bool>()) << "damping " << damping;
  }
}

TEST(TorchArapHessian, GradientOfTheTraceMatchesFiniteDifferences) {
  torch::manual_seed(11);
  const Mesh m{test::Perturb(TubeMesh(5, 6, 1.0, 2.0).V, 0.02, 8), TubeMesh(5, 6, 1.0, 2.0).F};
  const TorchArapHessian th(m.F, static_cast<int>(m.V.rows()));
  const torch::Tensor J = torch::randn({m.V.rows(), 3, 3}, torch::kDouble);
  torch::Tensor X = ToTorch(m.V).requires_grad_(true);
  const torch::Tensor trace = th.LatentHessian(X, J).trace();
  trace.backward();
  const torch::Tensor g = X.grad();
  const double h = 1e-6;
  double err = 0, scale = g.abs().max().item<double>();
  for (int i = 0; i < m.V.rows(); i += 3)
    for (int c = 0; c < 3; ++c) {
      torch::NoGradGuard no_grad;
      torch::Tensor Xp = ToTorch(m.V), Xm = ToTorch(m.V);
      Xp[i][c] += h;
      Xm[i][c] -= h;
      const double fd =
          (th.LatentHessian(Xp, J).trace() - th.LatentHessian(Xm, J).trace()).item<double>() /
          (2 * h);
      err = std::max(err, std::abs(fd - g[i][c].item<double>()));
    }
  EXPECT_LT(err, 1e-6 * scale);
}

// ApplyConstantPose is Apply with X held constant: the same product for every weight type,
// batched, in float and double, with damping; and its backward (H symmetric) equals autograd's
// through Apply.
TEST(TorchArapHessian, ConstantPoseProductEqualsApplyAndItsBackward) {
  torch::manual_seed(5);
  const Mesh tube = TubeMesh(6, 8, 1.0, 2.0);
  const int n = static_cast<int>(tube.V.rows());
  std::vector<torch::Tensor> poses;
  for (uint32_t s = 0; s < 3; ++s) poses.push_back(ToTorch(test::Perturb(tube.V, 0.05, 20 + s)));
  const torch::Tensor X = torch::stack(poses);  // (3, n, 3)
  for (WeightType w : {WeightType::kCotangentClamped, WeightType::kCotangent, WeightType::kUniform,
                       WeightType::kMeanValue})
    for (double damping : {0.0, 1e-3}) {
      const TorchArapHessian th(tube.F, n, w, damping);
      const torch::Tensor U = torch::randn({3, n, 3, 2}, torch::kDouble).requires_grad_(true);
      const torch::Tensor ref = th.Apply(X, U);
      const torch::Tensor fast = th.ApplyConstantPose(X, U);
      const double scale = ref.abs().max().item<double>();
      EXPECT_LT((fast - ref).abs().max().item<double>(), 1e-12 * scale)
          << WeightTypeName(w) << " damping " << damping;
      // Unbatched pose and field.
      EXPECT_LT((th.ApplyConstantPose(X[1], U[1]) - ref[1]).abs().max().item<double>(),
                1e-12 * scale);
      // Backward: the vector-Jacobian product with a random cotangent G.
      const torch::Tensor G = torch::randn_like(ref);
      const torch::Tensor g_ref = torch::autograd::grad({(ref * G).sum()}, {U})[0];
      const torch::Tensor g_fast = torch::autograd::grad({(fast * G).sum()}, {U})[0];
      EXPECT_LT((g_fast - g_ref).abs().max().item<double>(),
                1e-12 * g_ref.abs().max().item<double>());
      // float: the same product to float precision.
      const torch::Tensor f =
          th.ApplyConstantPose(X.to(torch::kFloat), U.detach().to(torch::kFloat));
      EXPECT_LT((f.to(torch::kDouble) - ref).abs().max().item<double>(), 1e-4 * scale);
    }
}

TEST(TorchArapHessian, ConstantPoseProductGivesNoGradientToThePose) {
  const Mesh tube = TubeMesh(4, 6, 1.0, 2.0);
  const int n = static_cast<int>(tube.V.rows());
  const TorchArapHessian th(tube.F, n);
  const torch::Tensor X = ToTorch(test::Perturb(tube.V, 0.05, 3)).requires_grad_(true);
  const torch::Tensor U = torch::randn({n, 3, 1}, torch::kDouble).requires_grad_(true);
  th.ApplyConstantPose(X, U).sum().backward();
  EXPECT_FALSE(X.grad().defined());
  EXPECT_TRUE(U.grad().defined());
}

// A pose far from the rest: the rest mesh bent and perturbed, so rotations differ per vertex.
MatrixX3d Deformed(const MatrixX3d& V, uint32_t seed) {
  MatrixX3d Y = V;
  for (Eigen::Index i = 0; i < Y.rows(); ++i) {
    const double a = 0.4 * Y(i, 2);
    const double x = Y(i, 0), z = Y(i, 2);
    Y(i, 0) = std::cos(a) * x - std::sin(a) * z;
    Y(i, 2) = std::sin(a) * x + std::cos(a) * z;
  }
  return test::Perturb(Y, 0.05, seed);
}

TEST(TorchArapEnergy, EqualsTheExactEnergyForEveryWeightType) {
  const Mesh m{test::Perturb(TubeMesh(6, 8, 1.0, 2.0).V, 0.02, 5), TubeMesh(6, 8, 1.0, 2.0).F};
  const MatrixX3d Y = Deformed(m.V, 6);
  for (WeightType w : {WeightType::kCotangentClamped, WeightType::kCotangent, WeightType::kUniform,
                       WeightType::kMeanValue}) {
    const TorchArapHessian th(m.F, static_cast<int>(m.V.rows()), w);
    const double ref = ArapEnergy(m.V, m.F, w).Value(Y);
    ASSERT_GT(ref, 1e-3) << WeightTypeName(w);
    EXPECT_NEAR(th.Energy(ToTorch(m.V), ToTorch(Y)).item<double>(), ref, 1e-12 * ref)
        << WeightTypeName(w);
  }
}

TEST(TorchArapEnergy, IsZeroAtRestAndUnderRigidMotionsAndBatches) {
  const Mesh m = CubeSphereMesh(4);
  const TorchArapHessian th(m.F, static_cast<int>(m.V.rows()));
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const MatrixX3d moved = (m.V * R.transpose()).rowwise() + Eigen::RowVector3d(1, -2, 3);
  const double norm = th.RestNorm(ToTorch(m.V)).item<double>();
  EXPECT_LT(th.Energy(ToTorch(m.V), ToTorch(m.V)).item<double>(), 1e-14 * norm);
  EXPECT_LT(th.Energy(ToTorch(m.V), ToTorch(moved)).item<double>(), 1e-13 * norm);
  // Batched: one energy per pair, each equal to the unbatched one.
  const MatrixX3d Y = Deformed(m.V, 9);
  const torch::Tensor X2 = torch::stack({ToTorch(m.V), ToTorch(Y)});
  const torch::Tensor Y2 = torch::stack({ToTorch(Y), ToTorch(m.V)});
  const torch::Tensor e = th.Energy(X2, Y2);
  ASSERT_EQ(e.dim(), 1);
  EXPECT_NEAR(e[0].item<double>(), th.Energy(ToTorch(m.V), ToTorch(Y)).item<double>(), 1e-12);
  EXPECT_NEAR(e[1].item<double>(), th.Energy(ToTorch(Y), ToTorch(m.V)).item<double>(), 1e-12);
}

TEST(TorchArapEnergy, GradientsMatchTheExactGradientAndFiniteDifferences) {
  const Mesh m{test::Perturb(TubeMesh(5, 6, 1.0, 2.0).V, 0.02, 8), TubeMesh(5, 6, 1.0, 2.0).F};
  const MatrixX3d Y = Deformed(m.V, 10);
  const TorchArapHessian th(m.F, static_cast<int>(m.V.rows()));
  torch::Tensor X = ToTorch(m.V).requires_grad_(true), Yt = ToTorch(Y).requires_grad_(true);
  th.Energy(X, Yt).backward();
  // In the pose: the foundation's exact gradient.
  MatrixX3d grad;
  ArapEnergy(m.V, m.F).Gradient(Y, &grad);
  const torch::Tensor gY = Yt.grad().contiguous();
  const Eigen::Map<const MatrixX3d> gy(gY.data_ptr<double>(), Y.rows(), 3);
  EXPECT_LT((gy - grad).cwiseAbs().maxCoeff(), 1e-11 * grad.cwiseAbs().maxCoeff());
  // In the rest pose (through the weights and the rest edges): central differences.
  const torch::Tensor gX = X.grad();
  const double h = 1e-6, scale = gX.abs().max().item<double>();
  double err = 0;
  for (int i = 0; i < m.V.rows(); i += 3)
    for (int c = 0; c < 3; ++c) {
      torch::NoGradGuard no_grad;
      torch::Tensor Xp = ToTorch(m.V), Xm = ToTorch(m.V);
      Xp[i][c] += h;
      Xm[i][c] -= h;
      const double fd =
          (th.Energy(Xp, ToTorch(Y)) - th.Energy(Xm, ToTorch(Y))).item<double>() / (2 * h);
      err = std::max(err, std::abs(fd - gX[i][c].item<double>()));
    }
  EXPECT_LT(err, 1e-6 * scale);
}

}  // namespace
}  // namespace glass
