#include <gtest/gtest.h>

#include "vae/parallel_linear.h"

namespace glass {
namespace {

// Values and gradients against torch's linear, for shapes that leave partial blocks (the split is
// 256 columns) and for an empty batch.
TEST(ParallelLinear, EqualsTorchLinearWithItsGradients) {
  torch::manual_seed(4);
  for (auto dims : {std::vector<int64_t>{5, 7, 3}, {16, 300, 600}, {3, 513, 257}, {0, 9, 4}}) {
    const int64_t R = dims[0], in = dims[1], out = dims[2];
    const torch::Tensor x = torch::randn({R, in}, torch::kDouble).requires_grad_(true);
    const torch::Tensor W = torch::randn({out, in}, torch::kDouble).requires_grad_(true);
    const torch::Tensor b = torch::randn({out}, torch::kDouble).requires_grad_(true);
    const torch::Tensor G = torch::randn({R, out}, torch::kDouble);
    const torch::Tensor ref = torch::nn::functional::linear(x, W, b);
    const auto gref = torch::autograd::grad({(ref * G).sum()}, {x, W, b});
    const torch::Tensor y = ParallelLinear(x, W, b);
    const auto g = torch::autograd::grad({(y * G).sum()}, {x, W, b});
    const double tol = 1e-12 * (1 + in);
    auto err = [](const torch::Tensor& a, const torch::Tensor& b) {
      return a.numel() == 0 ? 0.0 : (a - b).abs().max().item<double>();
    };
    EXPECT_EQ(y.sizes(), ref.sizes());
    EXPECT_LE(err(y, ref), tol) << R << "x" << in << "x" << out;
    for (int k = 0; k < 3; ++k)
      EXPECT_LE(err(g[k], gref[k]), tol)
          << "gradient " << k << " of " << R << "x" << in << "x" << out;
  }
}

TEST(ParallelLinear, FloatWithoutBiasAndTheSameBitsForEveryThreadCount) {
  torch::manual_seed(5);
  const torch::Tensor x = torch::randn({16, 1024});
  const torch::Tensor W = torch::randn({3000, 1024}).requires_grad_(true);
  const torch::Tensor ref = torch::nn::functional::linear(x, W);
  const int threads = at::get_num_threads();
  std::vector<torch::Tensor> ys, gs;
  for (int t : {1, 2}) {
    at::set_num_threads(t);
    const torch::Tensor y = ParallelLinear(x, W);
    ys.push_back(y.detach());
    gs.push_back(torch::autograd::grad({y.sum()}, {W})[0]);
  }
  at::set_num_threads(threads);
  EXPECT_LE((ys[0] - ref).abs().max().item<double>(), 1e-3);
  EXPECT_TRUE(torch::equal(ys[0], ys[1]));
  EXPECT_TRUE(torch::equal(gs[0], gs[1]));
}

}  // namespace
}  // namespace glass
