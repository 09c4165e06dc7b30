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
TEST(Vae, DecoderJvpWithTheIdentityIsTheJacobian) {
  for (bool sphere : {false, true}) {
    torch::manual_seed(1);
    VaeOptions o;
    o.num_vertices = 30;
    o.latent_dim = 6;
    o.decoder_hidden = {16, 24};
    o.normalize_codes = sphere;
    Vae vae(o);
    vae->to(torch::kDouble);
    const torch::Tensor z = torch::randn({3, 6}, torch::kDouble);
    const torch::Tensor J = vae->DecoderJacobian(z);
    const torch::Tensor I = torch::eye(6, torch::kDouble).expand({3, 6, 6});
    EXPECT_LT((vae->DecoderJvp(z, I) - J).abs().max().item<double>(), 1e-13) << sphere;
    // J v for a random v is the Jacobian's product with v.
    const torch::Tensor v = torch::randn({3, 6, 2}, torch::kDouble);
    const torch::Tensor Jv = torch::matmul(J.reshape({3, -1, 6}), v).reshape({3, 30, 3, 2});
    EXPECT_LT((vae->DecoderJvp(z, v) - Jv).abs().max().item<double>(), 1e-13) << sphere;
  }
}

// DecodeWithJvp is Decode and the closed-form Jacobian's product with V for the chosen rows, in
// one pass: equal values, and equal gradients in the weights for a loss on both outputs.
TEST(Vae, DecodeWithJvpEqualsDecodeAndJvpWithTheirGradients) {
  for (bool sphere : {false, true}) {
    torch::manual_seed(2);
    VaeOptions o;
    o.num_vertices = 25;
    o.latent_dim = 5;
    o.decoder_hidden = {12, 20};
    o.normalize_codes = sphere;
    Vae vae(o);
    vae->to(torch::kDouble);
    const torch::Tensor z = torch::randn({4, 5}, torch::kDouble);
    const torch::Tensor rows = torch::tensor({3, 1}, torch::kInt64);
    const torch::Tensor V = torch::randn({2, 5, 3}, torch::kDouble);
    const torch::Tensor A = torch::randn({4, 25, 3}, torch::kDouble);
    const torch::Tensor C = torch::randn({2, 25, 3, 3}, torch::kDouble);
    auto grads = [&] {
      std::vector<torch::Tensor> g;
      for (const auto& p : vae->parameters())
        if (p.grad().defined()) g.push_back(p.grad().clone());
      vae->zero_grad();
      return g;
    };
    // Independent route: DecoderJacobian (differentiable in the weights) times V.
    auto jacobian_times = [&](const torch::Tensor& zs, const torch::Tensor& Vs) {
      const int64_t M = zs.size(0), P = Vs.size(2);
      return torch::matmul(vae->DecoderJacobian(zs).reshape({M, -1, 5}), Vs).reshape({M, 25, 3, P});
    };
    const torch::Tensor X0 = vae->Decode(z), JV0 = jacobian_times(z.index_select(0, rows), V);
    ((X0 * A).sum() + (JV0 * C).sum()).backward();
    const std::vector<torch::Tensor> g0 = grads();
    const auto [X1, JV1] = vae->DecodeWithJvp(z, V, rows);
    ((X1 * A).sum() + (JV1 * C).sum()).backward();
    const std::vector<torch::Tensor> g1 = grads();
    EXPECT_LT((X1 - X0).abs().max().item<double>(), 1e-13) << sphere;
    EXPECT_LT((JV1 - JV0).abs().max().item<double>(), 1e-13) << sphere;
    ASSERT_EQ(g0.size(), g1.size());
    for (size_t i = 0; i < g0.size(); ++i)
      EXPECT_LT((g1[i] - g0[i]).abs().max().item<double>(),
                1e-12 * (1 + g0[i].abs().max().item<double>()))
          << "parameter " << i << " sphere " << sphere;
    // Without rows: every code.
    const torch::Tensor Vall = torch::randn({4, 5, 2}, torch::kDouble);
    EXPECT_LT(
        (vae->DecodeWithJvp(z, Vall).second - jacobian_times(z, Vall)).abs().max().item<double>(),
        1e-13);
  }
}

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
