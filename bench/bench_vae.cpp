// VAE benchmarks (issues 4 and 13). The headline rows measure training as `glass train` runs it:
// real poses (horse-poses 1–10 decimated to 1000 vertices, 1000 seeded blends of pose pairs,
// normalised as ShapeVae does), TrainOptions' defaults, batch 16, K = 32, float, one Adam step
// per iteration over a shuffled epoch order; ARAPReg exact or estimated by probes. Then the
// whole CLI path for one epoch (ShapeVae::Train), the parts of an ARAPReg step, the latent
// energy of Deep-MCMC, cube-sphere steps at N ≈ 1000 / 7000 for both architectures, and the
// double-precision latent Hessian of one shape.
//
//   build/bench/bench_vae --benchmark_filter=TrainStepReal
//
// Setup (model, data, optimiser) is outside the timed loops; thread counts are arguments.
#include <benchmark/benchmark.h>

#include <optional>
#include <random>

#include "bench_data.h"
#include "bench_torch.h"
#include "io/normalization.h"
#include "shapes/primitives.h"
#include "vae/losses.h"
#include "vae/model.h"
#include "vae/shape_vae.h"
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

// The real-pose training set: 1000 blends (1 − t) P_a + t P_b of horse poses a ≠ b, t ~ U(0, 1),
// in data units (for ShapeVae::Train) and normalised as a float tensor (for the stepper).
struct RealSet {
  MatrixX3i F;
  std::vector<MatrixX3d> poses;
  Normalization normalization;
  torch::Tensor shapes;  // (1000, N, 3) float, normalised
};

const RealSet* GetRealSet() {
  static std::optional<RealSet> cache;
  static bool tried = false;
  if (tried) return cache ? &*cache : nullptr;
  tried = true;
  std::optional<BenchPoses> h = HorsePoses(10, 1000);
  if (!h) return nullptr;
  RealSet r;
  r.F = h->F;
  r.poses = Blends(h->poses, 1000, 3);
  r.normalization = *FitBoundingBox(r.poses);
  r.shapes = NormalizedShapes(r.poses, r.normalization);
  cache = std::move(r);
  return &*cache;
}

#define REAL_SET_OR_SKIP(r)                                           \
  const RealSet* r = GetRealSet();                                    \
  if (!r) {                                                           \
    state.SkipWithError("../shared/data/horse-poses is not present"); \
    return;                                                           \
  }

// ARAPReg variants of the real-pose rows.
enum Mode { kPlain = 0, kExact4 = 1, kExact16 = 2, kProbes = 3 };

TrainOptions ModeOptions(int mode, int probes) {
  TrainOptions t;  // the CLI's defaults
  if (mode == kPlain) t.sigma = 0;
  if (mode == kExact4) {
    t.energy_probes = 0;
    t.energy_samples = 4;
  }
  if (mode == kExact16) {
    t.energy_probes = 0;
    t.energy_samples = 0;
  }
  if (mode == kProbes) {
    t.energy_probes = probes;
    t.energy_samples = 0;
  }
  return t;
}

std::string ModeLabel(int mode, int probes) {
  switch (mode) {
    case kPlain:
      return "no ARAPReg";
    case kExact4:
      return "ARAPReg exact, 4 of 16 shapes";
    case kExact16:
      return "ARAPReg exact, 16 shapes";
    default:
      return "ARAPReg " + std::to_string(probes) + " probe(s), 16 shapes";
  }
}

// Args: mode, probes, threads. One Adam step (batch 16) per iteration, batches in a shuffled
// epoch order as TrainVae draws them.
void BM_TrainStepReal(benchmark::State& state) {
  REAL_SET_OR_SKIP(r);
  const int mode = static_cast<int>(state.range(0)), probes = static_cast<int>(state.range(1));
  SetTorchThreads(static_cast<int>(state.range(2)));
  const TrainOptions t = ModeOptions(mode, probes);
  Vae vae = SeededVae(r->shapes.size(1));
  vae->train();
  VaeStepper stepper(vae, r->F, t, WeightType::kCotangentClamped);
  std::mt19937 rng(1);
  std::vector<int64_t> order(1000);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  size_t at = 0;
  auto batch = [&] {
    if (at + 16 > order.size()) at = 0;
    const torch::Tensor idx =
        torch::tensor(std::vector<int64_t>(order.begin() + at, order.begin() + at + 16));
    at += 16;
    return r->shapes.index_select(0, idx);
  };
  for (int i = 0; i < 3; ++i) stepper.Step(batch(), &rng);  // Adam state, allocator warm-up
  for (auto _ : state) {
    state.PauseTiming();
    const torch::Tensor x = batch();
    state.ResumeTiming();
    benchmark::DoNotOptimize(stepper.Step(x, &rng).total);
  }
  state.SetLabel("horse N=" + std::to_string(vae->options().num_vertices) + ", " +
                 ModeLabel(mode, probes) + ", " + std::to_string(state.range(2)) + " thread(s)");
}
BENCHMARK(BM_TrainStepReal)
    ->ArgsProduct({{kPlain, kExact4, kExact16}, {0}, {1, 2}})
    ->ArgsProduct({{kProbes}, {1, 2, 4, 8}, {1, 2}})
    ->Unit(benchmark::kMillisecond);

// Where an ARAPReg step's time goes, on a real batch of 16 (untrained model, 1 thread). Args:
// part, probes.
void BM_ArapRegPartsReal(benchmark::State& state) {
  REAL_SET_OR_SKIP(r);
  SetTorchThreads(1, 1);
  const int part = static_cast<int>(state.range(0));
  const int64_t P = state.range(1);
  Vae vae = SeededVae(r->shapes.size(1));
  const TorchArapHessian h(r->F, static_cast<int>(vae->options().num_vertices),
                           WeightType::kCotangentClamped, 1e-6);
  const torch::Tensor x = r->shapes.narrow(0, 0, 16);
  const torch::Tensor z = vae->Encode(x).mean.detach();
  const torch::Tensor X = vae->Decode(z).detach();
  const torch::Tensor V = OrthonormalProbes(16, 32, P, z.options());
  const torch::Tensor JV = vae->DecoderJvp(z, V).detach();
  for (auto _ : state) {
    if (part == 4) {
      vae->zero_grad();
      ArapRegProbeLoss(*vae, h, z, P).backward();
      continue;
    }
    torch::NoGradGuard g;
    if (part == 0) benchmark::DoNotOptimize(vae->Decode(z));
    if (part == 1) benchmark::DoNotOptimize(OrthonormalProbes(16, 32, P, z.options()));
    if (part == 2) benchmark::DoNotOptimize(vae->DecoderJvp(z, V));
    if (part == 3) benchmark::DoNotOptimize(h.ApplyConstantPose(X, JV));
  }
  static const char* kParts[] = {"decode", "probes", "decoder JVP", "H·(JV) incl. pose terms",
                                 "probe loss forward + backward"};
  state.SetLabel(std::string(kParts[part]) + ", 16 shapes, " + std::to_string(P) +
                 " probe(s), 1 thread");
}
BENCHMARK(BM_ArapRegPartsReal)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {1, 4}})
    ->Unit(benchmark::kMillisecond);

// ShapeVae::LatentEnergy as Deep-MCMC calls it (eval/mcmc.h): 20 codes z ~ N(0, 0.1² I) (the
// chains' prior scale) against 3 landmarks at N = 1000, with and without the gradient. Args:
// threads, gradient?
void BM_LatentEnergy(benchmark::State& state) {
  REAL_SET_OR_SKIP(r);
  // A model trained on three of the blends (200 epochs, setup), so decodes look like poses.
  const std::vector<MatrixX3d> landmarks(r->poses.begin(), r->poses.begin() + 3);
  static std::optional<ShapeVae> trained;
  if (!trained) {
    trained = *ShapeVae::Create(VaeOptions{}, r->F, static_cast<int>(r->poses[0].rows()),
                                r->normalization, 1);
    TrainOptions t;
    t.epochs = 200;
    t.patience = 0;
    (void)trained->Train(landmarks, t);
  }
  SetTorchThreads(static_cast<int>(state.range(0)));
  const ShapeVae& vae = *trained;
  const Eigen::MatrixXd Z = vae.SampleCodes(20, 3, 0.1);
  Eigen::MatrixXd G;
  for (auto _ : state)
    benchmark::DoNotOptimize(vae.LatentEnergy(Z, landmarks, state.range(1) ? &G : nullptr));
  state.SetLabel("20 codes x 3 landmarks, N=1000, " +
                 std::string(state.range(1) ? "with" : "without") + " gradient, " +
                 std::to_string(state.range(0)) + " thread(s)");
}
BENCHMARK(BM_LatentEnergy)->ArgsProduct({{1, 2}, {0, 1}})->Unit(benchmark::kMillisecond);

// The whole CLI path: ShapeVae::Create + Train for one epoch on the 1000 shapes (63 steps),
// fixed costs included (per step: the time / 63). Args: mode, probes, threads.
void BM_TrainEpochReal(benchmark::State& state) {
  REAL_SET_OR_SKIP(r);
  const int mode = static_cast<int>(state.range(0)), probes = static_cast<int>(state.range(1));
  TrainOptions t = ModeOptions(mode, probes);
  t.epochs = 1;
  t.threads = static_cast<int>(state.range(2));
  for (auto _ : state) {
    state.PauseTiming();
    ShapeVae vae = *ShapeVae::Create(VaeOptions{}, r->F, static_cast<int>(r->poses[0].rows()),
                                     r->normalization, 1);
    state.ResumeTiming();
    benchmark::DoNotOptimize(vae.Train(r->poses, t).ok());
  }
  state.SetLabel("horse N=1000, " + ModeLabel(mode, probes) + ", " +
                 std::to_string(state.range(2)) + " thread(s)");
}
BENCHMARK(BM_TrainEpochReal)
    ->ArgsProduct({{kPlain, kExact4}, {0}, {1, 2}})
    ->ArgsProduct({{kProbes}, {4}, {1, 2}})
    ->Iterations(2)
    ->Unit(benchmark::kMillisecond);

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

// Cube-sphere rows, for sizes and the architecture the real-pose rows do not cover. Args: sphere
// n (13: N = 1016, 34: N = 6938), point-MLP?, ARAPReg (the defaults)?, torch threads.
void BM_TrainStep(benchmark::State& state) {
  SetTorchThreads(static_cast<int>(state.range(3)));
  const Setup s = MakeSetup(state.range(0), 16);
  const bool point = state.range(1), energy = state.range(2);
  TrainOptions t;
  t.sigma = energy ? 1e-3 : 0.0;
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
    ->ArgsProduct({{13, 34}, {0, 1}, {0, 1}, {2}})
    ->Unit(benchmark::kMillisecond);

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
