// The three terms of the GLASS VAE loss (paper Sec. 3.2, eq. 3–5). All are means, so their scale
// does not depend on the batch size.
#pragma once

#include <torch/torch.h>

#include "vae/arap_hessian_torch.h"
#include "vae/model.h"
#include "vae/options.h"

namespace glass {

// Mean squared error between decoded (B, N, 3) and target (B, N, 3) normalised shapes.
torch::Tensor ReconstructionLoss(const torch::Tensor& decoded, const torch::Tensor& target);
// The same with row b's squared errors weighted by weights[b] (B, > 0): Σ_b w_b Σ_{n,c} (d − x)² /
// (Σ_b w_b · N · 3), a row of weight m counting as m copies of it would, without adding rows
// to the batch (and so to its moments). Equal to ReconstructionLoss (to rounding) for w = 1.
torch::Tensor ReconstructionLoss(const torch::Tensor& decoded, const torch::Tensor& target,
                                 const torch::Tensor& weights);

// Batch moment matching of codes z (B, K), B ≥ 2: mean_k(μ_k²) + mean_kl((Σ − I)_kl²) with μ the
// batch mean and Σ the unbiased batch covariance. With B ≤ K, Σ has rank ≤ B − 1 and the minimum
// is (K − B + 1)/K², not 0.
torch::Tensor GaussianMomentLoss(const torch::Tensor& z);

// ARAPReg: for each code z_b (M, K), H̄_b = J_bᵀ H(D(z_b)) J_b / RestNorm(D(z_b)), the latent
// Hessian of the relative energy z ↦ E(D(z) | D(z_b)) / Σw‖e‖² at z_b, with J_b the exact decoder
// Jacobian; penalty tr(H̄_b) (kTrace) or Σ max(λ_i, 0)^p (kPower), averaged over b.
// Differentiable in the decoder's weights through J; H and the normaliser are evaluated at D(z_b)
// but not differentiated. Differentiating them lets the decoder lower the penalty by reshaping
// its output instead of its Jacobian: on 5 horse poses (σ = 1e-3) samples came out 23% larger
// than the poses (the normaliser grows with size) and 25–80× further from them in ARAP energy.
// The penalty for given rest poses X (M, N, 3) and Jacobians J (M, N, 3, K).
torch::Tensor ArapRegPenalty(const TorchArapHessian& hessian, const torch::Tensor& X,
                             const torch::Tensor& J, EnergyPenalty penalty, double exponent);

torch::Tensor ArapRegLoss(VaeImpl& vae, const TorchArapHessian& hessian, const torch::Tensor& z,
                          EnergyPenalty penalty, double exponent);

// Probe directions for ArapRegProbeLoss: (M, K, P), each code's P columns the first P columns of
// a Haar-random K×K orthogonal matrix (QR of a Gaussian with the signs of R's diagonal taken out),
// so E[V Vᵀ] = (P/K) I, and P = K gives V Vᵀ = I exactly. Drawn from `gen` (default: torch's
// global generator).
torch::Tensor OrthonormalProbes(int64_t M, int64_t K, int64_t P, const torch::TensorOptions& opts,
                                c10::optional<at::Generator> gen = c10::nullopt);

// The probe estimate below from given rest poses X (M, N, 3) (constant) and JV (M, N, 3, P):
// `scale` · mean over b of Σ_p (J v_p)ᵀ H (J v_p) / RestNorm, with scale = K/P.
torch::Tensor ArapRegProbePenalty(const TorchArapHessian& hessian, const torch::Tensor& X,
                                  const torch::Tensor& JV, double scale);

// The probe (Hutchinson) estimate of ARAPReg's trace penalty: for each code z_b (M, K),
// (K/P) Σ_p (J_b v_p)ᵀ H(D(z_b)) (J_b v_p) / RestNorm(D(z_b)) with v = OrthonormalProbes, averaged
// over b. Unbiased for ArapRegLoss(kTrace) — E[v vᵀ] = (P/K) I — and equal to it for P = K; its
// gradient in the weights is unbiased for the exact one too (H and the normaliser constant, as
// there). Cost: P decoder-JVP columns per code instead of K.
torch::Tensor ArapRegProbeLoss(VaeImpl& vae, const TorchArapHessian& hessian,
                               const torch::Tensor& z, int64_t probes);

// LIMP-ARAP (the paper's baseline iv, after Cosmo et al. 2020 with the ARAP energy): each code
// z_a (B, K), B ≥ 2, is paired with another code z_b of the batch (a random cyclic pairing),
// z_t = (1 − t) z_a + t z_b with t ~ U(0, 1) per pair, and the loss is the mean over pairs of
// ½ (E(D(z_t) | X_a) + E(D(z_t) | X_b)), relative to Σw‖e‖² of each endpoint, with X = D(z) the
// endpoint decodes `decoded` (B, N, 3). Differentiable through all three decodes (the
// normalisers are held constant, as in ArapRegLoss). t and the pairing come from `gen`
// (default: torch's global generator).
torch::Tensor LimpArapLoss(VaeImpl& vae, const TorchArapHessian& hessian, const torch::Tensor& z,
                           const torch::Tensor& decoded,
                           c10::optional<at::Generator> gen = c10::nullopt);

}  // namespace glass
