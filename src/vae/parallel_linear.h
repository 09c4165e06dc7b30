// y = x Wᵀ + b with its three matrix products split into fixed column blocks that run on torch's
// intra-op threads. LibTorch 1.13 hands a linear layer to BLAS in one call, and glass runs
// OpenBLAS single-threaded (vae/trainer.h: SetTorchThreads), so a training step's GEMMs — most of
// its time — used one core. The blocks do not depend on the thread count, so neither do the
// results.
#pragma once

#include <torch/torch.h>

namespace glass {

// x (R, in), W (out, in), b (out) or undefined: (R, out), differentiable in x, W and b. CPU
// contiguous float/double; anything else falls back to torch::nn::functional::linear.
torch::Tensor ParallelLinear(const torch::Tensor& x, const torch::Tensor& W,
                             const torch::Tensor& b = {});

}  // namespace glass
