// Augmentation benchmarks (issue 5): the cost of one seed split into its parts (encode, latent
// Hessian, eigen-decomposition, decode, MMR, projection) and the whole seed, over a size sweep of
// the built-in tentacle (258 / 994 / 4002 vertices) and on horse-poses decimated to 1000 vertices
// when ../shared/data is present; MMR's max-cosine over sets of 500 to 8000 shapes; the
// orientation choice (augment.orientations) against sets of 500 and 2000.
//
//   build/bench/bench_augment
//
// Setup (a VAE trained for 100 epochs on the five poses, K = 32, the default architecture; one
// explored seed, its candidate scaled to E_rel = 2e-4 for the projection) runs once per size,
// outside the timed loops. One
// thread (torch and OpenBLAS): the run explores seeds on all cores, one seed per worker.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <map>
#include <random>

#include "augment/explore.h"
#include "augment/orientation.h"
#include "bench_data.h"
#include "eval/metrics.h"
#include "io/dataset.h"
#include "io/normalization.h"
#include "resolution/decimate.h"
#include "shapes/tentacle.h"
#include "solvers/arap_energy.h"
#include "vae/shape_vae.h"

namespace glass {
namespace {

struct Fixture {
  std::string name;
  MatrixX3i F;
  std::vector<MatrixX3d> poses;
  ShapeVae vae;
  CosineSet set{1};
  Eigen::VectorXd code;   // the seed's code l
  Eigen::MatrixXd H;      // H̄ at l
  Eigen::MatrixXd steps;  // s + 1 codes (the candidates' and l)
  MatrixX3d candidate;    // the winning candidate before projection
};

// 0, 1, 2: tentacles of 258, 994, 4002 vertices; 3: horse-poses 1–5 decimated to 1000.
const Fixture* Get(int which) {
  static std::map<int, std::unique_ptr<Fixture>> cache;
  if (cache.count(which)) return cache[which].get();
  auto f = std::make_unique<Fixture>();
  if (which < 3) {
    const int rings[] = {16, 62, 125}, per_ring[] = {16, 16, 32};
    const PoseSet set = TentaclePoses(rings[which], per_ring[which]);
    f->F = set.F;
    f->poses = set.poses;
    f->name = "tentacle";
  } else {
    std::optional<BenchPoses> h = HorsePoses(5, 1000);
    if (!h) return nullptr;
    f->F = h->F;
    f->poses = h->poses;
    f->name = "horse";
  }
  const int n = static_cast<int>(f->poses[0].rows());
  VaeOptions vo;
  f->vae = *ShapeVae::Create(vo, f->F, n, *FitBoundingBox(f->poses), 1);
  TrainOptions t;
  t.epochs = 100;
  t.patience = 0;
  t.threads = 1;
  (void)f->vae.Train(f->poses, t);
  SetVaeInferenceThreads();
  f->set = CosineSet(n);
  for (const MatrixX3d& P : f->poses) f->set.Add(f->vae.normalization().Apply(P));
  f->code = f->vae.Encode({f->poses[1]})->row(0).transpose();
  f->H = f->vae.LatentHessian(f->code);
  const AugmentOptions a;
  const SeedResult r = ExploreSeed(f->vae, f->poses[1], f->set, a, 7);
  f->steps = Eigen::MatrixXd(a.samples + 1, f->code.size());
  for (int j = 0; j < a.samples; ++j) f->steps.row(j) = r.code.transpose();
  f->steps.row(a.samples) = f->code.transpose();
  const std::vector<MatrixX3d> d = f->vae.Decode(f->steps.bottomRows(2));
  // The winner's residual candidate, its step lengthened until its energy is 2e-4, typical of a
  // run's candidates (the horse run's mean: 1.5e-4), so the projection has real work to do.
  const ArapEnergy energy(f->poses[1], f->F);
  for (double c = 1; c < 1e6; c *= 1.25) {
    f->candidate = f->poses[1] + c * (d[0] - d[1]);
    if (energy.RelativeValue(f->candidate) >= 2e-4) break;
  }
  cache[which] = std::move(f);
  return cache[which].get();
}

void Label(benchmark::State& state, const Fixture& f) {
  state.SetLabel(f.name + ", N=" + std::to_string(f.poses[0].rows()));
}

#define FIXTURE_OR_SKIP(f)                                            \
  const Fixture* f = Get(static_cast<int>(state.range(0)));           \
  if (!f) {                                                           \
    state.SkipWithError("../shared/data/horse-poses is not present"); \
    return;                                                           \
  }

void BM_SeedEncode(benchmark::State& state) {
  FIXTURE_OR_SKIP(f);
  for (auto _ : state) benchmark::DoNotOptimize(f->vae.Encode({f->poses[1]}));
  Label(state, *f);
}

void BM_SeedLatentHessian(benchmark::State& state) {
  FIXTURE_OR_SKIP(f);
  for (auto _ : state) benchmark::DoNotOptimize(f->vae.LatentHessian(f->code));
  Label(state, *f);
}

void BM_SeedEigen(benchmark::State& state) {
  FIXTURE_OR_SKIP(f);
  for (auto _ : state) benchmark::DoNotOptimize(SmallestModes(f->H, 4));
  Label(state, *f);
}

void BM_SeedDecode(benchmark::State& state) {
  FIXTURE_OR_SKIP(f);
  for (auto _ : state) benchmark::DoNotOptimize(f->vae.DecodeNormalized(f->steps));
  Label(state, *f);
}

void BM_SeedProjection(benchmark::State& state) {
  FIXTURE_OR_SKIP(f);
  MatrixX3d X;
  for (auto _ : state) ProjectShape(f->poses[1], f->F, f->candidate, &X);
  Label(state, *f);
}

void BM_ExploreSeed(benchmark::State& state) {
  FIXTURE_OR_SKIP(f);
  uint64_t seed = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(ExploreSeed(f->vae, f->poses[1], f->set, AugmentOptions{}, ++seed));
  Label(state, *f);
}

#define SIZES ->DenseRange(0, 3)->Unit(benchmark::kMillisecond)
BENCHMARK(BM_SeedEncode) SIZES;
BENCHMARK(BM_SeedLatentHessian) SIZES;
BENCHMARK(BM_SeedEigen) SIZES;
BENCHMARK(BM_SeedDecode) SIZES;
BENCHMARK(BM_SeedProjection) SIZES;
BENCHMARK(BM_ExploreSeed) SIZES;

// MMR of s = 3 candidates against a set of range(0) shapes at N = 1000 (random shapes: the cost
// does not depend on the values).
void BM_MmrSelect(benchmark::State& state) {
  const int n = 1000, size = static_cast<int>(state.range(0));
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  auto shape = [&] {
    MatrixX3d X(n, 3);
    for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = normal(rng);
    return X;
  };
  CosineSet set(n);
  for (int i = 0; i < size; ++i) set.Add(shape());
  const std::vector<MatrixX3d> candidates = {shape(), shape(), shape()};
  const MatrixX3d seed = shape();
  for (auto _ : state) benchmark::DoNotOptimize(MmrSelect(candidates, seed, set, 0.1));
  state.SetLabel("N=1000, set " + std::to_string(size));
}
BENCHMARK(BM_MmrSelect)->Arg(500)->Arg(2000)->Arg(8000)->Unit(benchmark::kMillisecond);

// The orientation choice of augment.orientations = landmarks, once per accepted shape on the
// committing thread: a shape and its turns onto the 5 tentacle landmarks (994 vertices) against a
// set of range(0) shapes, the landmarks under 1% noise, each turned by a random rotation as in a
// turned set (the exact search stops early, so the cost depends on the values).
void BM_OrientFarthest(benchmark::State& state) {
  const PoseSet lm = TentaclePoses(62, 16);
  std::mt19937 rng(4);
  std::normal_distribution<double> normal(0.0, 0.01);
  auto noisy_turned = [&](int i) {
    MatrixX3d X = lm.poses[i % lm.poses.size()];
    for (Eigen::Index k = 0; k < X.size(); ++k) X.data()[k] += normal(rng);
    Eigen::Quaterniond q(normal(rng) + 1, normal(rng) * 30, normal(rng) * 30, normal(rng) * 30);
    return MatrixX3d(X * q.normalized().toRotationMatrix().transpose());
  };
  std::vector<MatrixX3d> set;
  for (int i = 0; i < state.range(0); ++i) set.push_back(noisy_turned(i));
  const std::vector<MatrixX3d> normalized = NormalizeEach(set);
  const MatrixX3d X = noisy_turned(2);
  for (auto _ : state) benchmark::DoNotOptimize(OrientFarthest(X, lm.poses, normalized));
  state.SetLabel("N=994, 5 landmarks, set " + std::to_string(state.range(0)) + ", 1 thread");
}
BENCHMARK(BM_OrientFarthest)->Arg(500)->Arg(2000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace glass

BENCHMARK_MAIN();
