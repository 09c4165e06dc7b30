// The VAE loss terms against values computed by hand or by independent routes.
#include <gtest/gtest.h>

#include <random>

#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "test_util.h"
#include "vae/losses.h"

namespace glass {
namespace {

torch::Tensor ToTorch(const MatrixX3d& V) {
  torch::Tensor t = torch::empty({V.rows(), 3}, torch::kDouble);
  std::memcpy(t.data_ptr<double>(), V.data(), sizeof(double) * V.size());
  return t;
}

Vae SmallVae(int64_t n, int64_t k) {
  torch::manual_seed(3);
  VaeOptions o;
  o.num_vertices = n;
  o.latent_dim = k;
  o.encoder_hidden = {16};
  o.decoder_hidden = {24, 32};
  Vae vae(o);
  vae->to(torch::kDouble);
  return vae;
}

TEST(Losses, ReconstructionIsTheMeanSquaredError) {
  const torch::Tensor a = torch::zeros({2, 2, 3}, torch::kDouble);
  torch::Tensor b = a.clone();
  b[0][0][0] = 2.0;  // one squared error of 4 over 12 entries
  EXPECT_DOUBLE_EQ(ReconstructionLoss(a, b).item<double>(), 4.0 / 12.0);
}

// Integer weights count a row as that many copies: the weighted loss of a batch is the plain
// loss of the batch with each row repeated w times; unit weights give the plain loss.
TEST(Losses, WeightedReconstructionCountsARowAsItsWeightInCopies) {
  torch::manual_seed(1);
  const torch::Tensor d = torch::randn({3, 5, 3}, torch::kDouble),
                      x = torch::randn({3, 5, 3}, torch::kDouble);
  const torch::Tensor w = torch::tensor({1.0, 4.0, 2.0}, torch::kDouble);
  const torch::Tensor rows = torch::tensor({0, 1, 1, 1, 1, 2, 2}, torch::kInt64);
  const double copied =
      ReconstructionLoss(d.index_select(0, rows), x.index_select(0, rows)).item<double>();
  EXPECT_NEAR(ReconstructionLoss(d, x, w).item<double>(), copied, 1e-14 * copied);
  EXPECT_NEAR(ReconstructionLoss(d, x, torch::ones({3}, torch::kDouble)).item<double>(),
              ReconstructionLoss(d, x).item<double>(), 1e-15);
  // Negative control: the weights matter.
  EXPECT_GT(std::abs(ReconstructionLoss(d, x, w).item<double>() -
                     ReconstructionLoss(d, x).item<double>()),
            1e-3);
}

TEST(Losses, GaussianMomentsByHand) {
  // z = (1, 0), (−1, 0): mean 0, unbiased covariance diag(2, 0); (Σ − I)² = diag(1, 1) → 2/4.
  const torch::Tensor z = torch::tensor({1.0, 0.0, -1.0, 0.0}, torch::kDouble).view({2, 2});
  EXPECT_DOUBLE_EQ(GaussianMomentLoss(z).item<double>(), 0.5);
  // Shifting every code by (1, 1) adds mean_k μ_k² = 1 and leaves the covariance.
  EXPECT_DOUBLE_EQ(GaussianMomentLoss(z + 1.0).item<double>(), 1.5);
  // Codes whose unbiased covariance is exactly I (±e_k scaled by √(B−1)/√2 … here B = 4, K = 2):
  // rows (a, 0), (−a, 0), (0, a), (0, −a) give Σ = diag(2a², 2a²)/3 = I for a² = 3/2.
  const double s = std::sqrt(1.5);
  const torch::Tensor w =
      torch::tensor({s, 0.0, -s, 0.0, 0.0, s, 0.0, -s}, torch::kDouble).view({4, 2});
  EXPECT_NEAR(GaussianMomentLoss(w).item<double>(), 0.0, 1e-15);
}

TEST(Losses, ArapRegTraceEqualsTraceOfTheRelativeLatentHessian) {
  const Mesh m = CubeSphereMesh(3);
  const int64_t n = m.V.rows(), K = 5;
  Vae vae = SmallVae(n, K);
  const TorchArapHessian h(m.F, static_cast<int>(n));
  torch::manual_seed(4);
  const torch::Tensor z = torch::randn({3, K}, torch::kDouble);
  torch::NoGradGuard g;
  double expected_trace = 0, expected_sq = 0;
  for (int b = 0; b < 3; ++b) {
    const torch::Tensor zb = z.slice(0, b, b + 1);
    const torch::Tensor X = vae->Decode(zb)[0];
    const torch::Tensor Hbar = h.LatentHessian(X, vae->DecoderJacobian(zb)[0]) / h.RestNorm(X);
    expected_trace += Hbar.trace().item<double>() / 3;
    expected_sq += Hbar.pow(2).sum().item<double>() / 3;  // Σλ² = ‖H̄‖²_F for symmetric H̄
  }
  const double trace = ArapRegLoss(*vae, h, z, EnergyPenalty::kTrace, 1).item<double>();
  EXPECT_NEAR(trace, expected_trace, 1e-12 * expected_trace);
  EXPECT_NEAR(ArapRegLoss(*vae, h, z, EnergyPenalty::kPower, 1).item<double>(), expected_trace,
              1e-9 * expected_trace);
  EXPECT_NEAR(ArapRegLoss(*vae, h, z, EnergyPenalty::kPower, 2).item<double>(), expected_sq,
              1e-9 * expected_sq);
}

TEST(Losses, OrthonormalProbesAreOrthonormalWithIsotropicMean) {
  torch::manual_seed(8);
  const int64_t K = 6, P = 2, draws = 4000;
  const torch::Tensor V = OrthonormalProbes(draws, K, P, torch::dtype(torch::kDouble));
  EXPECT_EQ(V.sizes(), (std::vector<int64_t>{draws, K, P}));
  const torch::Tensor VtV = torch::matmul(V.transpose(1, 2), V);
  EXPECT_LT((VtV - torch::eye(P, torch::kDouble)).abs().max().item<double>(), 1e-12);
  // E[V Vᵀ] = (P/K) I: every entry of the sample mean within 5 standard errors.
  const torch::Tensor VVt = torch::matmul(V, V.transpose(1, 2));  // (draws, K, K)
  const torch::Tensor mean = VVt.mean(0), se = VVt.std(0) / std::sqrt(static_cast<double>(draws));
  const torch::Tensor target = torch::eye(K, torch::kDouble) * (static_cast<double>(P) / K);
  EXPECT_TRUE(((mean - target).abs() <= 5 * se + 1e-12).all().item<bool>())
      << (mean - target).abs().max().item<double>();
  // P ≥ K: the identity (the exact trace).
  EXPECT_TRUE(torch::equal(OrthonormalProbes(2, 3, 5, torch::dtype(torch::kDouble))[1],
                           torch::eye(3, torch::kDouble)));
}

TEST(Losses, ProbeEstimateWithAllDirectionsIsTheExactTrace) {
  const Mesh m = CubeSphereMesh(3);
  const int64_t n = m.V.rows(), K = 5;
  Vae vae = SmallVae(n, K);
  const TorchArapHessian h(m.F, static_cast<int>(n));
  torch::manual_seed(4);
  const torch::Tensor z = torch::randn({3, K}, torch::kDouble);
  const double exact = ArapRegLoss(*vae, h, z, EnergyPenalty::kTrace, 1).item<double>();
  EXPECT_NEAR(ArapRegProbeLoss(*vae, h, z, K).item<double>(), exact, 1e-12 * exact);
  EXPECT_NEAR(ArapRegProbeLoss(*vae, h, z, K + 3).item<double>(), exact, 1e-12 * exact);
}

// The probe estimate and its gradient in the weights are unbiased: over many draws the means
// lie within 4 standard errors of the exact values; the same estimate without the K/P factor (a
// biased control) does not.
TEST(Losses, ProbeEstimateAndItsGradientAreUnbiased) {
  const Mesh m = CubeSphereMesh(3);
  const int64_t n = m.V.rows(), K = 5, P = 2, draws = 2000;
  Vae vae = SmallVae(n, K);
  const TorchArapHessian h(m.F, static_cast<int>(n));
  torch::manual_seed(4);
  const torch::Tensor z = torch::randn({2, K}, torch::kDouble);
  auto flat_grad = [&] {
    std::vector<torch::Tensor> g;
    for (const auto& p : vae->parameters())
      g.push_back(p.grad().defined() ? p.grad().reshape({-1}).clone()
                                     : torch::zeros({p.numel()}, torch::kDouble));
    vae->zero_grad();
    return torch::cat(g);
  };
  vae->zero_grad();
  torch::Tensor exact = ArapRegLoss(*vae, h, z, EnergyPenalty::kTrace, 1);
  exact.backward();
  const double T = exact.item<double>();
  const torch::Tensor g = flat_grad();
  std::vector<double> values;
  std::vector<torch::Tensor> grads;
  for (int d = 0; d < draws; ++d) {
    torch::Tensor e = ArapRegProbeLoss(*vae, h, z, P);
    e.backward();
    values.push_back(e.item<double>());
    grads.push_back(flat_grad());
  }
  const torch::Tensor v = torch::tensor(values, torch::kDouble);
  const double mean = v.mean().item<double>(), se = v.std().item<double>() / std::sqrt(draws);
  ASSERT_GT(se, 0);  // the estimate is random
  EXPECT_LT(std::abs(mean - T), 4 * se) << "mean " << mean << " exact " << T;
  const double unscaled = mean * P / K;  // the control
  EXPECT_GT(std::abs(unscaled - T), 4 * se * P / K);
  const torch::Tensor G = torch::stack(grads);  // (draws, params)
  // ‖mean − g‖² has expectation Σ se² over the components: at most twice that, while the
  // unscaled control's error is far larger.
  const double se2 = (G.var(0) / static_cast<double>(draws)).sum().item<double>();
  EXPECT_LT((G.mean(0) - g).pow(2).sum().item<double>(), 2 * se2);
  EXPECT_GT((G.mean(0) * (double(P) / K) - g).pow(2).sum().item<double>(), 10 * se2);
}

// Scaling a shape leaves the relative latent Hessian unchanged: J scales by c, H(cX) = H(X) for
// cotangent weights, Σw‖e‖² scales by c². This is why one σ serves every mesh size.
TEST(Losses, RelativeLatentHessianIsScaleFree) {
  const Mesh m = CubeSphereMesh(3);
  const TorchArapHessian h(m.F, static_cast<int>(m.V.rows()));
  const torch::Tensor X = ToTorch(test::Perturb(m.V, 0.05, 2));
  torch::manual_seed(5);
  const torch::Tensor J = torch::randn({m.V.rows(), 3, 4}, torch::kDouble);
  const torch::Tensor a = h.LatentHessian(X, J) / h.RestNorm(X);
  const torch::Tensor b = h.LatentHessian(7.0 * X, 7.0 * J) / h.RestNorm(7.0 * X);
  EXPECT_LT((a - b).abs().max().item<double>(), 1e-12 * a.abs().max().item<double>());
}

// The loss's gradient in the decoder weights matches central differences of the penalty with the
// rest poses held at D(z): the rest pose is a constant of the loss by design (losses.h).
TEST(Losses, ArapRegGradientMatchesFiniteDifferences) {
  const Mesh m = CubeSphereMesh(2);
  const int64_t n = m.V.rows(), K = 3;
  Vae vae = SmallVae(n, K);
  const TorchArapHessian h(m.F, static_cast<int>(n));
  torch::manual_seed(6);
  const torch::Tensor z = torch::randn({2, K}, torch::kDouble);
  torch::Tensor X0;
  {
    torch::NoGradGuard g;
    X0 = vae->Decode(z);
  }
  for (EnergyPenalty p : {EnergyPenalty::kTrace, EnergyPenalty::kPower}) {
    for (const char* name : {"decoder0.weight", "decoder2.weight"}) {
      vae->zero_grad();
      ArapRegLoss(*vae, h, z, p, 2.0).backward();
      torch::Tensor W = vae->named_parameters()[name];
      const torch::Tensor grad = W.grad().clone();
      torch::NoGradGuard g;
      std::mt19937 rng(7);
      for (int trial = 0; trial < 6; ++trial) {
        const int64_t r = rng() % W.size(0), c = rng() % W.size(1);
        const double w0 = W[r][c].item<double>(), eps = 1e-6;
        W[r][c] = w0 + eps;
        const double up = ArapRegPenalty(h, X0, vae->DecoderJacobian(z), p, 2.0).item<double>();
        W[r][c] = w0 - eps;
        const double down = ArapRegPenalty(h, X0, vae->DecoderJacobian(z), p, 2.0).item<double>();
        W[r][c] = w0;
        const double fd = (up - down) / (2 * eps), an = grad[r][c].item<double>();
        EXPECT_NEAR(an, fd, 1e-6 * std::max(1.0, std::abs(fd))) << name << " " << r << "," << c;
      }
    }
  }
}

MatrixX3d ToPose(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return Eigen::Map<const MatrixX3d>(c.data_ptr<double>(), c.size(0), 3);
}

// The LIMP-ARAP loss against the foundation's double-precision energy on the same draws (torch's
// generator reseeded: the same pairing and t), and its gradient against central differences.
TEST(Losses, LimpArapIsTheMeanEndpointEnergyOfASegmentPoint) {
  const Mesh m = CubeSphereMesh(3);
  const int64_t n = m.V.rows(), K = 4, B = 3;
  Vae vae = SmallVae(n, K);
  const TorchArapHessian h(m.F, static_cast<int>(n));
  torch::manual_seed(8);
  const torch::Tensor z = torch::randn({B, K}, torch::kDouble);
  torch::NoGradGuard g;
  const torch::Tensor X = vae->Decode(z);
  torch::manual_seed(9);
  const double loss = LimpArapLoss(*vae, h, z, X).item<double>();
  torch::manual_seed(9);
  const torch::Tensor a = torch::randperm(B, torch::kInt64), b = a.roll(1);
  const torch::Tensor t = torch::rand({B, 1}, torch::kDouble);
  double expected = 0;
  for (int64_t p = 0; p < B; ++p) {
    const int64_t ia = a[p].item<int64_t>(), ib = b[p].item<int64_t>();
    ASSERT_NE(ia, ib);
    const double tp = t[p][0].item<double>();
    const MatrixX3d Xt = ToPose(vae->Decode(((1 - tp) * z[ia] + tp * z[ib]).unsqueeze(0))[0]);
    const ArapEnergy ea(ToPose(X[ia]), m.F), eb(ToPose(X[ib]), m.F);
    expected += 0.5 * (ea.RelativeValue(Xt) + eb.RelativeValue(Xt)) / B;
  }
  ASSERT_GT(expected, 0);
  EXPECT_NEAR(loss, expected, 1e-11 * expected);
}

TEST(Losses, LimpArapGradientMatchesFiniteDifferences) {
  const Mesh m = CubeSphereMesh(2);
  const int64_t n = m.V.rows(), K = 3, B = 3;
  Vae vae = SmallVae(n, K);
  const TorchArapHessian h(m.F, static_cast<int>(n));
  torch::manual_seed(10);
  const torch::Tensor z = torch::randn({B, K}, torch::kDouble);
  torch::Tensor norm0;  // the normalisers are constants of the loss: held at the start's decodes
  {
    torch::NoGradGuard g;
    norm0 = h.RestNorm(vae->Decode(z));
  }
  // The loss with the normalisers held fixed, written out from the definition (same draws).
  auto fixed_loss = [&] {
    torch::manual_seed(11);
    const torch::Tensor a = torch::randperm(B, torch::kInt64), b = a.roll(1);
    const torch::Tensor t = torch::rand({B, 1}, torch::kDouble);
    const torch::Tensor X = vae->Decode(z);
    const torch::Tensor Xt = vae->Decode((1 - t) * z.index_select(0, a) + t * z.index_select(0, b));
    return (0.5 * (h.Energy(X.index_select(0, a), Xt) / norm0.index_select(0, a) +
                   h.Energy(X.index_select(0, b), Xt) / norm0.index_select(0, b)))
        .mean();
  };
  for (const char* name : {"decoder0.weight", "decoder2.weight"}) {
    vae->zero_grad();
    torch::manual_seed(11);
    LimpArapLoss(*vae, h, z, vae->Decode(z)).backward();
    torch::Tensor W = vae->named_parameters()[name];
    const torch::Tensor grad = W.grad().clone();
    torch::NoGradGuard g;
    std::mt19937 rng(12);
    for (int trial = 0; trial < 6; ++trial) {
      const int64_t r = rng() % W.size(0), c = rng() % W.size(1);
      const double w0 = W[r][c].item<double>(), eps = 1e-6;
      W[r][c] = w0 + eps;
      const double up = fixed_loss().item<double>();
      W[r][c] = w0 - eps;
      const double down = fixed_loss().item<double>();
      W[r][c] = w0;
      const double fd = (up - down) / (2 * eps), an = grad[r][c].item<double>();
      EXPECT_NEAR(an, fd, 1e-6 * std::max(1e-3, std::abs(fd))) << name << " " << r << "," << c;
    }
  }
}

}  // namespace
}  // namespace glass
