#include "vae/adam.h"

#include <ATen/Parallel.h>

#include <Eigen/Core>
#include <cmath>

namespace glass {

FusedAdam::FusedAdam(std::vector<torch::Tensor> params, const AdamOptions& options)
    : params_(std::move(params)), o_(options) {
  for (const torch::Tensor& p : params_) {
    TORCH_CHECK(p.is_contiguous() && p.device().is_cpu(),
                "FusedAdam: parameters must be contiguous CPU tensors");
    TORCH_CHECK(p.scalar_type() == torch::kFloat || p.scalar_type() == torch::kDouble,
                "FusedAdam: parameters must be float or double");
    m_.push_back(torch::zeros_like(p));
    v_.push_back(torch::zeros_like(p));
  }
}

namespace {

// Blocks of this many entries keep the three statements below inside L1/L2 between them.
constexpr int64_t kBlock = 4096;

template <class T>
void Update(T* p, const T* g, T* m, T* v, int64_t n, T b1, T b2, T step_size, T sqrt_bc2, T eps) {
  using Array = Eigen::Array<T, Eigen::Dynamic, 1>;
  at::parallel_for(0, n, 8 * kBlock, [&](int64_t begin, int64_t end) {
    for (int64_t b = begin; b < end; b += kBlock) {
      const int64_t len = std::min(kBlock, end - b);
      Eigen::Map<Array> P(p + b, len), M(m + b, len), V(v + b, len);
      const Eigen::Map<const Array> G(g + b, len);
      // Same operations, in the same order and precision, as torch::optim::Adam.
      M = M * b1 + (T(1) - b1) * G;
      V = V * b2 + (T(1) - b2) * G * G;
      P = P - step_size * (M / (V.sqrt() / sqrt_bc2 + eps));
    }
  });
}

}  // namespace

void FusedAdam::Step() {
  ++step_;
  const double bc1 = 1.0 - std::pow(o_.beta1, static_cast<double>(step_));
  const double bc2 = 1.0 - std::pow(o_.beta2, static_cast<double>(step_));
  const double step_size = o_.learning_rate / bc1;
  const double sqrt_bc2 = std::sqrt(bc2);
  torch::NoGradGuard no_grad;
  for (size_t i = 0; i < params_.size(); ++i) {
    torch::Tensor& p = params_[i];
    if (!p.grad().defined()) continue;
    const torch::Tensor g = p.grad().contiguous();
    const int64_t n = p.numel();
    if (p.scalar_type() == torch::kFloat)
      Update<float>(p.data_ptr<float>(), g.data_ptr<float>(), m_[i].data_ptr<float>(),
                    v_[i].data_ptr<float>(), n, static_cast<float>(o_.beta1),
                    static_cast<float>(o_.beta2), static_cast<float>(step_size),
                    static_cast<float>(sqrt_bc2), static_cast<float>(o_.eps));
    else
      Update<double>(p.data_ptr<double>(), g.data_ptr<double>(), m_[i].data_ptr<double>(),
                     v_[i].data_ptr<double>(), n, o_.beta1, o_.beta2, step_size, sqrt_bc2, o_.eps);
  }
  ZeroGrad();
}

void FusedAdam::ZeroGrad() {
  for (torch::Tensor& p : params_) p.mutable_grad().reset();
}

}  // namespace glass
