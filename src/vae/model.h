// The GLASS variational autoencoder over the vertex positions of one fixed topology (paper
// Sec. 3.2): the torch module. Training is in vae/trainer.h, the torch-free API (checkpoints,
// encode/decode/sample/interpolate) in vae/shape_vae.h.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "vae/options.h"

namespace glass {

struct VaeEncoding {
  torch::Tensor mean;     // (B, K)
  torch::Tensor log_std;  // (B, K)
};

class VaeImpl : public torch::nn::Module {
 public:
  explicit VaeImpl(const VaeOptions& options);

  // x (B, N, 3) normalised shapes → code distribution.
  VaeEncoding Encode(const torch::Tensor& x);
  // z (B, K) → shapes (B, N, 3) (z is first projected to the unit sphere if normalize_codes).
  torch::Tensor Decode(const torch::Tensor& z);
  // The decoder's Jacobian ∂D/∂z at z (B, K): (B, N, 3, K), in closed form for the ReLU MLP
  // (W_L diag(1[a_{L−1} > 0]) W_{L−1} … W_1), differentiable in the weights: one forward pass
  // instead of K backward passes. With normalize_codes it includes the sphere projection's
  // Jacobian (I − ẑẑᵀ)/‖z‖.
  torch::Tensor DecoderJacobian(const torch::Tensor& z);
  // J(z) V, the decoder's Jacobian applied to P latent directions per code, for z (B, K) and
  // V (B, K, P): (B, N, 3, P). The forward pass of the masked linear network (P columns instead
  // of DecoderJacobian's K: the cost of ARAPReg's probe estimator), i.e. DecodeWithJvp(z, V)'s
  // second half; with V = I_K it equals DecoderJacobian(z). Differentiable in the weights and V.
  torch::Tensor DecoderJvp(const torch::Tensor& z, const torch::Tensor& V);
  // Decode(z) and, for the codes z[rows] (rows (M) int64; undefined = all B), the JVP
  // J(z[rows]) V with V (M, K, P), in one pass: each layer multiplies the B activations and the
  // M·P directions in ONE matrix product, so its weights are read once (a batch of 16 leaves the
  // products memory-bound, README "VAE training") and the ReLU masks come from the decode
  // itself. Returns {(B, N, 3), (M, N, 3, P)}, both differentiable in the weights.
  std::pair<torch::Tensor, torch::Tensor> DecodeWithJvp(const torch::Tensor& z,
                                                        const torch::Tensor& V,
                                                        const torch::Tensor& rows = {});

  const VaeOptions& options() const { return options_; }

 private:
  VaeOptions options_;
  torch::nn::Sequential encoder_{nullptr};        // kFlat: flattened x → features
  std::vector<torch::nn::Linear> encoder_layers_;  // kFlat: encoder_'s Linear layers, in order
  torch::nn::Sequential point_encoder_{nullptr};  // kPointMlp: per-point features
  torch::nn::Linear pool_fc_{nullptr};            // kPointMlp: FC after max-pool
  torch::nn::Linear mean_head_{nullptr}, log_std_head_{nullptr};
  std::vector<torch::nn::Linear> decoder_;  // registered as "decoder<i>"
};
TORCH_MODULE(Vae);

}  // namespace glass
