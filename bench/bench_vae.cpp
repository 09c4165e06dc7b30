// VAE benchmarks (issue 4): one Adam step and one epoch at N ≈ 1000 and ≈ 7000 vertices, K = 32,
// batch 16, with and without ARAPReg, for both architectures; the latent Hessian per shape; and
// the parts of an ARAPReg step (decoder Jacobian, Hessian product, backward).
//
//   build/bench/bench_vae --benchmark_filter=Step
//
// Shapes are cube-spheres (1016 / 6938 vertices) under seeded random affine maps; setup (model,
// data, optimiser) is outside the timed loops.
#include <benchmark/benchmark.h>

#include <random>

#include "shapes/primitives.h"
#include "vae/losses.h"
#include "vae/model.h"
#include "vae/trainer.h"

namespace glass {
namespace {

struct Setup {
  Mesh mesh;
  torch::Tensor shapes;  // (S, N, 3) float
};

// 1016 (n = 13) or 6938 (n = 34) vertices; `count` seeded random affine poses.
Setup MakeSetup(int64_t n, int count) {
  Setup s;
  s.mesh = CubeSphereMesh(static_cast<int>(n));
  torch::manual_seed(7);
  const int64_t N = s.mesh.V.rows();
  torch::Tensor V = torch::empty({N, 3}, torch::kDouble);
  std::memcpy(V.data_ptr<double>(), s.mesh.V.data(), sizeof(double) * N * 3);
  const torch::Tensor A =
      torch::eye(3, torch::kDouble) + 0.2 * torch::randn({count, 3, 3}, torch::kDouble);
  s.shapes = (0.3 * torch::matmul(V.unsqueeze(0), A)).to(torch::kFloat);
  return s;
}

VaeOptions Options(const Setup& s, bool point_mlp) {
  VaeOptions o;
  o.num_vertices = s.mesh.V.rows();
  o.latent_dim = 32;
  o.architecture = point_mlp ? VaeArchitecture::kPointMlp : VaeArchitecture::kFlat;
  return o;
}

void Label(benchmark::State& state, const Setup& s, bool point_mlp, double sigma) {
  state.SetLabel(std::string(point_mlp ? "point-mlp" : "flat") + ", N=" +
                 std::to_string(s.mesh.V.rows()) + (sigma > 0 ? ", ARAPReg" : ", no ARAPReg"));
}

// Args: sphere n, point-MLP?, ARAPReg?, ARAPReg samples per batch (0 = all 16), torch threads
// (0 = all cores).
void BM_TrainStep(benchmark::State& state) {
  SetTorchThreads(static_cast<int>(state.range(4)));
  const Setup s = MakeSetup(state.range(0), 16);
  const bool point = state.range(1), energy = state.range(2);
  TrainOptions t;
  t.sigma = energy ? 1e-3 : 0.0;
  t.energy_samples = static_cast<int>(state.range(3));
  torch::manual_seed(1);
  Vae vae(Options(s, point));
  vae->train();
  VaeStepper stepper(vae, s.mesh.F, t, WeightType::kCotangentClamped);
  std::mt19937 rng(1);
  stepper.Step(s.shapes, &rng);  // Adam's state is allocated on the first step: not timed
  for (auto _ : state) benchmark::DoNotOptimize(stepper.Step(s.shapes, &rng).total);
  Label(state, s, point, t.sigma);
}
BENCHMARK(BM_TrainStep)
    ->ArgsProduct({{13, 34}, {0, 1}, {0, 1}, {4}, {0}})
    ->Args({13, 0, 1, 1, 0})
    ->Args({13, 0, 1, 16, 0})
    ->Args({13, 0, 0, 4, 1})
    ->Args({13, 0, 1, 1, 1})
    ->Unit(benchmark::kMillisecond);

// One epoch over 1000 shapes (63 steps of 16) at N ≈ 1000 (the unit of the 300-epoch target) and
// N ≈ 7000.
void BM_TrainEpoch(benchmark::State& state) {
  const Setup s = MakeSetup(state.range(3), 1000);
  const bool point = state.range(0), energy = state.range(1);
  TrainOptions t;
  t.epochs = 1;
  t.sigma = energy ? 1e-3 : 0.0;
  t.energy_every = static_cast<int>(state.range(2));
  t.checkpoint_every = 1;
  for (auto _ : state) {
    state.PauseTiming();
    torch::manual_seed(1);
    Vae vae(Options(s, point));
    state.ResumeTiming();
    benchmark::DoNotOptimize(TrainVae(vae, s.shapes, s.mesh.F, t).ok());
  }
  Label(state, s, point, t.sigma);
}
// Args: point-MLP?, ARAPReg?, energy_every, sphere n.
BENCHMARK(BM_TrainEpoch)
    ->ArgsProduct({{0, 1}, {0, 1}, {1}, {13, 34}})
    ->Args({0, 1, 4, 13})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

// Parts of the ARAPReg term for 4 shapes, K = 32, flat decoder.
void BM_ArapRegParts(benchmark::State& state) {
  const Setup s = MakeSetup(state.range(0), 4);
  torch::manual_seed(1);
  Vae vae(Options(s, false));
  const TorchArapHessian h(s.mesh.F, static_cast<int>(s.mesh.V.rows()));
  const torch::Tensor z = torch::randn({4, 32});
  const int part = static_cast<int>(state.range(1));
  for (auto _ : state) {
    if (part == 0) {
      torch::NoGradGuard g;
      benchmark::DoNotOptimize(vae->DecoderJacobian(z));
    } else if (part == 1) {
      torch::NoGradGuard g;
      const torch::Tensor X = vae->Decode(z), J = vae->DecoderJacobian(z);
      benchmark::DoNotOptimize(h.Apply(X, J));
    } else {
      vae->zero_grad();
      ArapRegLoss(*vae, h, z, EnergyPenalty::kTrace, 1.0).backward();
    }
  }
  static const char* kParts[] = {"Jacobian", "Jacobian + H·J", "loss forward + backward"};
  state.SetLabel(std::string(kParts[part]) + ", 4 shapes, N=" + std::to_string(s.mesh.V.rows()));
}
BENCHMARK(BM_ArapRegParts)->ArgsProduct({{13, 34}, {0, 1, 2}})->Unit(benchmark::kMillisecond);

// The double-precision latent Hessian of one shape (what augmentation computes per seed).
void BM_LatentHessian(benchmark::State& state) {
  const Setup s = MakeSetup(state.range(0), 1);
  torch::manual_seed(1);
  Vae vae(Options(s, false));
  vae->to(torch::kDouble);
  const TorchArapHessian h(s.mesh.F, static_cast<int>(s.mesh.V.rows()));
  const torch::Tensor z = torch::randn({1, 32}, torch::kDouble);
  torch::NoGradGuard g;
  for (auto _ : state) {
    const torch::Tensor X = vae->Decode(z)[0], J = vae->DecoderJacobian(z)[0];
    benchmark::DoNotOptimize(h.LatentHessian(X, J));
  }
  state.SetLabel("N=" + std::to_string(s.mesh.V.rows()) + ", K=32");
}
BENCHMARK(BM_LatentHessian)->Arg(13)->Arg(34)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace glass

BENCHMARK_MAIN();
