#include <gtest/gtest.h>

#include "vae/adam.h"

namespace glass {
namespace {

// A small two-layer module and a fixed regression batch: the same gradients feed both optimisers.
struct Problem {
  torch::nn::Sequential net{nullptr};
  torch::Tensor x, y;
  explicit Problem(torch::Dtype dtype) {
    torch::manual_seed(3);
    net = torch::nn::Sequential(torch::nn::Linear(7, 11), torch::nn::ReLU(),
                                torch::nn::Linear(11, 5));
    net->to(dtype);
    x = torch::randn({9, 7}, dtype);
    y = torch::randn({9, 5}, dtype);
  }
  torch::Tensor Loss() { return torch::mse_loss(net->forward(x), y); }
};

torch::Tensor Flat(torch::nn::Module& m) {
  std::vector<torch::Tensor> v;
  for (const auto& p : m.parameters()) v.push_back(p.detach().reshape({-1}).clone());
  return torch::cat(v);
}

// Torch's Adam and FusedAdam from the same start, 25 steps each on their own trajectory.
void ExpectSameTrajectory(torch::Dtype dtype, double tol) {
  Problem a(dtype), b(dtype);
  torch::optim::Adam reference(a.net->parameters(), torch::optim::AdamOptions(3e-2));
  FusedAdam fused(b.net->parameters(), AdamOptions{3e-2});
  for (int step = 0; step < 25; ++step) {
    reference.zero_grad();
    a.Loss().backward();
    reference.step();
    b.Loss().backward();
    fused.Step();
    const torch::Tensor pa = Flat(*a.net), pb = Flat(*b.net);
    ASSERT_LE((pa - pb).abs().max().item<double>(), tol * (1 + pa.abs().max().item<double>()))
        << "step " << step;
  }
  EXPECT_EQ(fused.steps(), 25);
}

TEST(FusedAdam, FollowsTorchAdamInDouble) { ExpectSameTrajectory(torch::kDouble, 1e-13); }

// float: torch's vectorised kernels may fuse or reorder a multiply-add; 25 steps of lr 3e-2
// move weights by O(1), so agreement to a few float ulps per step is the expected precision.
TEST(FusedAdam, FollowsTorchAdamInFloat) { ExpectSameTrajectory(torch::kFloat, 2e-5); }

TEST(FusedAdam, ReleasesGradientsAndSkipsParametersWithout) {
  Problem p(torch::kDouble);
  FusedAdam adam(p.net->parameters());
  p.Loss().backward();
  adam.Step();
  for (const auto& q : p.net->parameters()) EXPECT_FALSE(q.grad().defined());
  // No gradient: Step leaves the weights alone (but counts the step, as torch does per param).
  const torch::Tensor before = Flat(*p.net);
  adam.Step();
  EXPECT_TRUE(torch::equal(before, Flat(*p.net)));
}

TEST(FusedAdam, TheFirstStepMovesEachWeightByTheLearningRate) {
  // Bias correction makes step 1 −lr · g / (|g| + ε) per entry: a hand-checkable value.
  torch::Tensor w = torch::tensor({1.0, -2.0, 0.5}, torch::kDouble).requires_grad_(true);
  FusedAdam adam({w}, AdamOptions{0.1});
  (w * torch::tensor({3.0, -1.0, 0.0}, torch::kDouble)).sum().backward();
  adam.Step();
  const torch::Tensor expected =
      torch::tensor({1.0 - 0.1 * 3 / (3 + 1e-8), -2.0 + 0.1 / (1 + 1e-8), 0.5}, torch::kDouble);
  EXPECT_LE((w.detach() - expected).abs().max().item<double>(), 1e-14);
}

}  // namespace
}  // namespace glass
