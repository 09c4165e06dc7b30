#include "vae/losses.h"

namespace glass {

torch::Tensor ReconstructionLoss(const torch::Tensor& decoded, const torch::Tensor& target) {
  return torch::mse_loss(decoded, target);
}

torch::Tensor ReconstructionLoss(const torch::Tensor& decoded, const torch::Tensor& target,
                                 const torch::Tensor& weights) {
  const torch::Tensor per_row = (decoded - target).pow(2).sum({1, 2});
  return (per_row * weights).sum() / (weights.sum() * static_cast<double>(decoded.size(1) * 3));
}

torch::Tensor GaussianMomentLoss(const torch::Tensor& z) {
  const int64_t B = z.size(0), K = z.size(1);
  const torch::Tensor mu = z.mean(0);
  const torch::Tensor c = z - mu;
  const torch::Tensor cov = c.t().matmul(c) / static_cast<double>(B - 1);
  return mu.pow(2).mean() + (cov - torch::eye(K, z.options())).pow(2).mean();
}

torch::Tensor ArapRegPenalty(const TorchArapHessian& hessian, const torch::Tensor& X,
                             const torch::Tensor& J, EnergyPenalty penalty, double exponent) {
  const torch::Tensor norm = hessian.RestNorm(X);  // (M)
  if (penalty == EnergyPenalty::kTrace) {
    // tr(Jᵀ H J) = Σ_k J_k · (H J)_k: no K×K product or eigendecomposition needed.
    const torch::Tensor tr = (J * hessian.ApplyConstantPose(X, J)).sum({1, 2, 3});
    return (tr / norm).mean();
  }
  const torch::Tensor Hbar = hessian.LatentHessian(X, J) / norm.view({-1, 1, 1});
  const torch::Tensor ev = torch::linalg_eigvalsh(Hbar).clamp_min(0.0);
  return ev.pow(exponent).sum(1).mean();
}

torch::Tensor ArapRegLoss(VaeImpl& vae, const TorchArapHessian& hessian, const torch::Tensor& z,
                          EnergyPenalty penalty, double exponent) {
  // The rest pose enters as a constant (see header): the gradient flows through J only.
  return ArapRegPenalty(hessian, vae.Decode(z).detach(), vae.DecoderJacobian(z), penalty, exponent);
}

torch::Tensor OrthonormalProbes(int64_t M, int64_t K, int64_t P, const torch::TensorOptions& opts,
                                c10::optional<at::Generator> gen) {
  if (P >= K) return torch::eye(K, opts).expand({M, K, K}).contiguous();
  const auto [Q, R] = torch::linalg_qr(torch::randn({M, K, P}, gen, opts));
  // Q · sign(diag R) is Haar-distributed (Mezzadri 2007); plain Q is not.
  return Q * torch::sign(R.diagonal(0, 1, 2)).unsqueeze(1);
}

torch::Tensor ArapRegProbePenalty(const TorchArapHessian& hessian, const torch::Tensor& X,
                                  const torch::Tensor& JV, double scale) {
  const torch::Tensor quad = (JV * hessian.ApplyConstantPose(X, JV)).sum({1, 2, 3});  // (M)
  return (quad / hessian.RestNorm(X.detach())).mean() * scale;
}

torch::Tensor ArapRegProbeLoss(VaeImpl& vae, const TorchArapHessian& hessian,
                               const torch::Tensor& z, int64_t probes) {
  const int64_t M = z.size(0), K = z.size(1), P = std::min(probes, K);
  const auto [X, JV] = vae.DecodeWithJvp(z, OrthonormalProbes(M, K, P, z.options()));
  return ArapRegProbePenalty(hessian, X.detach(), JV,
                             static_cast<double>(K) / static_cast<double>(P));
}

torch::Tensor LimpArapLoss(VaeImpl& vae, const TorchArapHessian& hessian, const torch::Tensor& z,
                           const torch::Tensor& decoded, c10::optional<at::Generator> gen) {
  const int64_t B = z.size(0);
  const torch::Tensor a = torch::randperm(B, gen, torch::dtype(torch::kInt64).device(z.device()));
  const torch::Tensor b = a.roll(1);
  const torch::Tensor t = torch::rand({B, 1}, gen, z.options());
  const torch::Tensor Xt = vae.Decode((1 - t) * z.index_select(0, a) + t * z.index_select(0, b));
  const torch::Tensor Xa = decoded.index_select(0, a), Xb = decoded.index_select(0, b);
  const torch::Tensor ea = hessian.Energy(Xa, Xt) / hessian.RestNorm(Xa).detach();
  const torch::Tensor eb = hessian.Energy(Xb, Xt) / hessian.RestNorm(Xb).detach();
  return (0.5 * (ea + eb)).mean();
}

}  // namespace glass
