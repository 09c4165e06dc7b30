// The rest-pose ARAP Hessian as a differentiable torch computation (ARAPReg; GLASS Sec. 3.2 and
// eq. 5): at a pose X taken as the rest pose,
//   H(X) = 2 (L − B C⁻¹ Bᵀ),   the exact Hessian of E(· | X) at X (solvers/arap_energy.h),
// with uᵀ L u = Σ_i Σ_j w_ij ‖u_i − u_j‖², B the cross-product coupling of positions and per-vertex
// rotations, C_i = Σ_j w_ij (‖e_ij‖² I − e_ij e_ijᵀ). H is never formed: Apply multiplies it with a
// stack of displacement fields (e.g. the decoder Jacobian's K columns), differentiably in X.
// Tensors are double or float, on any device; shapes are (N, 3) for poses, (N, 3, K) for fields,
// or batched: (B, N, 3) poses with (B, N, 3, K) fields, every result then gaining a leading B.
#pragma once

#include <torch/torch.h>

#include "common/mesh.h"
#include "solvers/geometry.h"

namespace glass {

class TorchArapHessian {
 public:
  // F #F×3 faces of the fixed topology with N vertices; weights as in ArapEnergy (clamped
  // cotangent by default, recomputed from X on every call).
  // `damping` δ ≥ 0 replaces C_i by C_i + δ (tr C_i / 3 + 1e-30) I: 0 (default) is exact; training
  // uses a small δ because a poorly decoded shape can have vertices whose clamped weights leave
  // C_i singular. Damping only increases H in the PSD order. A vertex with C_i = 0 (in no face,
  // or every weight of its ring clamped to 0) has B_i = 0 and no rotation term, damped or not.
  // Vertices in no face are allowed: their rows and columns of H are 0.
  TorchArapHessian(const MatrixX3i& F, int num_vertices,
                   WeightType weights = WeightType::kCotangentClamped, double damping = 0.0);

  // Directed edge weights w_ij at pose X (N, 3), one per one-ring slot (CSR order of
  // BuildTopology): shape (2#E).
  torch::Tensor SlotWeights(const torch::Tensor& X) const;

  // H(X) U for U (N, 3, K): (N, 3, K).
  torch::Tensor Apply(const torch::Tensor& X, const torch::Tensor& U) const;

  // H(X) U as Apply, with X held constant (no gradient to X; U keeps its gradient) and computed by
  // two fused passes over the one-rings instead of ~40 tensor ops: ARAPReg's product during
  // training, where the rest pose is a constant (vae/losses.h). H is symmetric, so the backward
  // of U ↦ H U is the same product on the incoming gradient. CPU float/double; other devices fall
  // back to Apply on a detached X.
  torch::Tensor ApplyConstantPose(const torch::Tensor& X, const torch::Tensor& U) const;

  // The latent Hessian H̄ = Jᵀ H(X) J for J (N, 3, K): (K, K), symmetric PSD up to round-off.
  // Undamped (damping 0), where a vertex's C_i is exactly singular and the exact product is
  // NaN, H̄ is that of damping kSingularDamping, the exact one's limit.
  torch::Tensor LatentHessian(const torch::Tensor& X, const torch::Tensor& J) const;
  static constexpr double kSingularDamping = 1e-10;

  // Σ_i Σ_j w_ij ‖x_i − x_j‖² at X (ArapEnergy::rest_norm): the normaliser that makes
  // E(· | X) / RestNorm(X), and its Hessian, free of scale and resolution. Scalar, or (B).
  torch::Tensor RestNorm(const torch::Tensor& X) const;

  // The ARAP energy E(Y | X) = Σ_i Σ_j w_ij(X) ‖(y_i − y_j) − R_i (x_i − x_j)‖² of a pose Y with
  // X as the rest pose (ArapEnergy::Value), R_i the optimal rotations. X, Y (N, 3) or (B, N, 3):
  // a scalar or (B). Differentiable in X and Y; the rotations are fitted without gradient (signed
  // SVD of the one-ring covariances), which by the envelope theorem still gives the exact
  // gradient of the minimum over rotations. Used by LIMP-ARAP training and latent HMC.
  torch::Tensor Energy(const torch::Tensor& X, const torch::Tensor& Y) const;

  int num_vertices() const { return num_vertices_; }

 private:
  torch::Tensor ApplyDamped(const torch::Tensor& X, const torch::Tensor& U, double damping) const;
  int num_vertices_;
  WeightType weights_;
  double damping_;
  torch::Tensor slot_i_, slot_j_;  // (S) int64: slot k is the directed edge i → j
  torch::Tensor slot_reverse_;     // (S) int64: the slot of j → i
  torch::Tensor ring_offsets_;     // (N + 1) int64: vertex i's slots are [offsets[i], offsets[i+1])
  // Per face corner c of face f (opposite edge (b, d)): the slots b→d and d→b it weighs
  // (cotangent), or a→b and a→d (mean value); -1 where absent.
  torch::Tensor corner_a_, corner_b_, corner_d_;  // (3#F) vertex ids
  torch::Tensor corner_slot1_, corner_slot2_;     // (3#F) slot ids
};

}  // namespace glass
