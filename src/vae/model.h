// The GLASS variational autoencoder over the vertex positions of one fixed topology (paper
// Sec. 3.2). Work in progress (issue 4): architectures, encode/decode and the decoder's exact
// Jacobian; training, checkpoints and the CLI are not built yet.
#pragma once

#include <torch/torch.h>

#include <vector>

namespace glass {

enum class VaeArchitecture {
  kFlat,      // FC on the flattened 3N coordinates (the cheap default for a fixed topology)
  kPointMlp,  // the authors' encoder: shared per-point MLP 3→256→512→K, max-pool, FC K→K
};

struct VaeOptions {
  int64_t num_vertices = 0;  // N
  int64_t latent_dim = 32;   // K
  VaeArchitecture architecture = VaeArchitecture::kFlat;
  std::vector<int64_t> encoder_hidden = {512, 256};  // kFlat encoder widths
  std::vector<int64_t> decoder_hidden = {512, 1024};  // decoder K → … → 3N (ReLU, linear output)
};

struct VaeEncoding {
  torch::Tensor mean;     // (B, K)
  torch::Tensor log_std;  // (B, K)
};

class VaeImpl : public torch::nn::Module {
 public:
  explicit VaeImpl(const VaeOptions& options);

  // x (B, N, 3) normalised shapes → code distribution.
  VaeEncoding Encode(const torch::Tensor& x);
  // z (B, K) → shapes (B, N, 3).
  torch::Tensor Decode(const torch::Tensor& z);
  // The decoder's Jacobian ∂D/∂z at z (B, K): (B, N, 3, K), in closed form for the ReLU MLP
  // (W_L diag(1[a_{L−1} > 0]) W_{L−1} … W_1), differentiable in the weights: one forward pass
  // instead of K backward passes.
  torch::Tensor DecoderJacobian(const torch::Tensor& z);

  const VaeOptions& options() const { return options_; }

 private:
  VaeOptions options_;
  torch::nn::Sequential encoder_{nullptr};        // kFlat: flattened x → features
  torch::nn::Sequential point_encoder_{nullptr};  // kPointMlp: per-point features
  torch::nn::Linear pool_fc_{nullptr};            // kPointMlp: FC after max-pool
  torch::nn::Linear mean_head_{nullptr}, log_std_head_{nullptr};
  std::vector<torch::nn::Linear> decoder_;  // registered as "decoder<i>"
};
TORCH_MODULE(Vae);

}  // namespace glass
