// Adam (Kingma & Ba 2015) with the update of each parameter fused into one pass over its weights,
// gradient and two moment buffers. torch::optim::Adam (LibTorch 1.13) makes six passes per
// parameter (mul_, add_, mul_, addcmul_, sqrt, addcdiv_, plus zero_grad), each streaming the 4.8 M
// floats of the GLASS VAE through memory (README, "VAE training"). The arithmetic is torch's,
// operation for operation:
//   m ← β₁ m + (1 − β₁) g,  v ← β₂ v + (1 − β₂) g²,
//   p ← p − (lr / (1 − β₁ᵗ)) · m / (√v / √(1 − β₂ᵗ) + ε),
// so the two agree to float rounding (tests/test_adam.cpp).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace glass {

struct AdamOptions {
  double learning_rate = 1e-3;  // lr
  double beta1 = 0.9;           // β₁, first-moment decay
  double beta2 = 0.999;         // β₂, second-moment decay
  double eps = 1e-8;            // ε, added to the bias-corrected √v
};

class FusedAdam {
 public:
  // params: float or double CPU tensors (a module's parameters()); the moments start at zero.
  FusedAdam(std::vector<torch::Tensor> params, const AdamOptions& options = {});

  // One update of every parameter with a defined gradient; afterwards each gradient is released
  // (set undefined), so the next backward writes fresh gradients instead of accumulating into
  // zeroed ones — the zero_grad pass is saved as well.
  void Step();
  // Releases every gradient without updating (as Step does after updating).
  void ZeroGrad();

  int64_t steps() const { return step_; }
  double learning_rate() const { return o_.learning_rate; }
  void set_learning_rate(double lr) { o_.learning_rate = lr; }

 private:
  std::vector<torch::Tensor> params_, m_, v_;
  AdamOptions o_;
  int64_t step_ = 0;
};

}  // namespace glass
