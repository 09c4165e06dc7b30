#include "vae/losses.h"

namespace glass {

torch::Tensor ReconstructionLoss(const torch::Tensor& decoded, const torch::Tensor& target) {
  return torch::mse_loss(decoded, target);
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
    const torch::Tensor tr = (J * hessian.Apply(X, J)).sum({1, 2, 3});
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

torch::Tensor LimpArapLoss(VaeImpl& vae, const TorchArapHessian& hessian, const torch::Tensor& z,
                           const torch::Tensor& decoded) {
  const int64_t B = z.size(0);
  const torch::Tensor a = torch::randperm(B, torch::dtype(torch::kInt64).device(z.device()));
  const torch::Tensor b = a.roll(1);
  const torch::Tensor t = torch::rand({B, 1}, z.options());
  const torch::Tensor Xt = vae.Decode((1 - t) * z.index_select(0, a) + t * z.index_select(0, b));
  const torch::Tensor Xa = decoded.index_select(0, a), Xb = decoded.index_select(0, b);
  const torch::Tensor ea = hessian.Energy(Xa, Xt) / hessian.RestNorm(Xa).detach();
  const torch::Tensor eb = hessian.Energy(Xb, Xt) / hessian.RestNorm(Xb).detach();
  return (0.5 * (ea + eb)).mean();
}

}  // namespace glass
