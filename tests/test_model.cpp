#include <gtest/gtest.h>

#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "test_util.h"
#include "vae/arap_hessian_torch.h"
#include "vae/model.h"

namespace glass {
namespace {

MatrixX3d ToEigen(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kDouble).contiguous();
  MatrixX3d X(c.size(0), 3);
  std::memcpy(X.data(), c.data_ptr<double>(), sizeof(double) * X.size());
  return X;
}

Vae SmallVae(int64_t n, int64_t k, VaeArchitecture arch = VaeArchitecture::kFlat) {
  torch::manual_seed(1);
  VaeOptions o;
  o.num_vertices = n;
  o.latent_dim = k;
  o.architecture = arch;
  o.encoder_hidden = {64, 32};
  o.decoder_hidden = {64, 128};
  o.point_hidden = {16, 24};
  Vae vae(o);
  vae->to(torch::kDouble);
  return vae;
}

TEST(Vae, ShapesOfEncodeAndDecodeForBothArchitectures) {
  for (VaeArchitecture a : {VaeArchitecture::kFlat, VaeArchitecture::kPointMlp}) {
    Vae vae = SmallVae(50, 8, a);
    const torch::Tensor x = torch::randn({4, 50, 3}, torch::kDouble);
    const VaeEncoding e = vae->Encode(x);
    EXPECT_EQ(e.mean.sizes(), (std::vector<int64_t>{4, 8}));
    EXPECT_EQ(e.log_std.sizes(), (std::vector<int64_t>{4, 8}));
    EXPECT_EQ(vae->Decode(e.mean).sizes(), (std::vector<int64_t>{4, 50, 3}));
  }
}

TEST(Vae, ClosedFormDecoderJacobianEqualsAutograd) {
  Vae vae = SmallVae(30, 6);
  const torch::Tensor z = torch::randn({2, 6}, torch::kDouble);
  const torch::Tensor J = vae->DecoderJacobian(z);  // (2, 30, 3, 6)
  for (int b = 0; b < 2; ++b) {
    torch::Tensor zb = z.slice(0, b, b + 1).clone().requires_grad_(true);
    const torch::Tensor y = vae->Decode(zb).reshape({-1});
    for (int64_t r = 0; r < y.size(0); r += 7) {
      const torch::Tensor g = torch::autograd::grad({y[r]}, {zb}, {}, true)[0].reshape({-1});
      const torch::Tensor ref = J[b].reshape({-1, 6})[r];
      EXPECT_LT((g - ref).abs().max().item<double>(), 1e-12) << "row " << r;
    }
  }
}

// H̄ = Jᵀ H(D(z0)) J is the Hessian of z ↦ E(D(z) | D(z0)) at z0 (finite differences of the exact
// energy; the ReLU decoder is linear near z0, so no second-derivative term of D enters).
TEST(Vae, LatentHessianEqualsFiniteDifferenceHessianOfTheEnergy) {
  const Mesh m = CubeSphereMesh(3);
  const int64_t n = m.V.rows(), K = 4;
  Vae vae = SmallVae(n, K);
  torch::NoGradGuard no_grad;
  const torch::Tensor z0 = torch::randn({1, K}, torch::kDouble);
  const MatrixX3d X0 = ToEigen(vae->Decode(z0)[0]);
  const ArapEnergy E(X0, m.F);
  const TorchArapHessian th(m.F, static_cast<int>(n));
  const torch::Tensor Hbar = th.LatentHessian(vae->Decode(z0)[0], vae->DecoderJacobian(z0)[0]);
  auto f = [&](const torch::Tensor& dz) { return E.Value(ToEigen(vae->Decode(z0 + dz)[0])); };
  const double h = 1e-4;
  double err = 0;
  for (int a = 0; a < K; ++a)
    for (int b = 0; b < K; ++b) {
      torch::Tensor ea = torch::zeros({1, K}, torch::kDouble),
                    eb = torch::zeros({1, K}, torch::kDouble);
      ea[0][a] = h;
      eb[0][b] = h;
      const double fd = (f(ea + eb) - f(ea - eb) - f(-ea + eb) + f(-ea - eb)) / (4 * h * h);
      err = std::max(err, std::abs(fd - Hbar[a][b].item<double>()));
    }
  EXPECT_LT(err, 1e-5 * Hbar.abs().max().item<double>());
  // Eigenvalues are ≥ 0 to round-off.
  const auto [ev, U] = torch::linalg_eigh(Hbar);
  EXPECT_GT(ev.min().item<double>(), -1e-10 * ev.max().item<double>());
  // The smallest eigen-direction changes E less than random unit directions (to second order in
  // the step: t small enough that the cubic term is below 1e-6 of the change).
  const double t = 1e-3;
  const double e_min = f(t * U.select(1, 0).unsqueeze(0));
  EXPECT_NEAR(e_min, 0.5 * t * t * ev[0].item<double>(), 1e-3 * e_min);
  for (int trial = 0; trial < 20; ++trial) {
    torch::Tensor r = torch::randn({1, K}, torch::kDouble);
    r = r / r.norm();
    EXPECT_LE(e_min, f(t * r) * (1 + 1e-6)) << "random direction " << trial;
  }
}

TEST(Vae, SaveLoadGivesBitIdenticalDecodes) {
  Vae vae = SmallVae(20, 5);
  const std::string path = test::TempDir() + "/vae.pt";
  torch::save(vae, path);
  Vae loaded = SmallVae(20, 5);
  torch::manual_seed(99);
  for (auto& p : loaded->parameters()) {
    torch::NoGradGuard g;
    p.normal_();
  }
  torch::load(loaded, path);
  torch::NoGradGuard g;
  const torch::Tensor z = torch::randn({3, 5}, torch::kDouble);
  EXPECT_TRUE(torch::equal(vae->Decode(z), loaded->Decode(z)));
}

}  // namespace
}  // namespace glass
