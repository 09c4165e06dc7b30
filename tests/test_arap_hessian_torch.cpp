#include <gtest/gtest.h>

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

}  // namespace
}  // namespace glass
