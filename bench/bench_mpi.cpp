// MPI benchmarks (issue 18): the two parts of an augmentation round on N ranks, run as
//
//   build/bench/bench_mpi                                   (N = 1)
//   mpirun --oversubscribe -np 2 build/bench/bench_mpi      (N = 2; --allow-run-as-root as root)
//
// - BM_ShardedStep: one data-parallel Adam step of the real-pose training (horse-poses 1–10
//   decimated to 1000 or 7000 vertices, 1000 blends, glass train's defaults: batch 16, K = 32,
//   ARAPReg with 4 probes or off), S = N shards (train.micro_batches 0), one torch thread per rank.
//   Counters: steps/s, the gradient all-reduce's payload per rank (8 bytes per weight: the exact
//   fixed-point sum), and the seconds per step in the fixed-point conversions and the all-reduce.
// - BM_ExploreBlock: the seeds of one block (4 per rank) explored on their ranks and gathered
//   at rank 0, as a round does (horse, 1000 or 7000 vertices, a VAE trained 100 epochs):
//   seeds/s.
// Every rank runs every benchmark with fixed iteration counts (the collectives must match); rank 0
// prints. Setup is outside the timed loops.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <memory>
#include <numeric>
#include <optional>
#include <random>

#include "augment/explore.h"
#include "bench_data.h"
#include "bench_torch.h"
#include "common/comm.h"
#include "common/process.h"
#include "io/mesh_io.h"
#include "io/normalization.h"
#include "vae/model.h"
#include "vae/shape_vae.h"
#include "vae/trainer.h"

namespace glass {
namespace {

const Comm* world = &SelfComm();

struct RealSet {
  MatrixX3i F;
  std::vector<MatrixX3d> landmarks;
  torch::Tensor shapes;  // (1000, N, 3) float, normalised
};
// horse-poses 1–10 decimated to `vertices` (1000 or 7000), 1000 blends.
const RealSet* GetRealSet(int vertices) {
  static std::map<int, std::optional<RealSet>> cache;
  if (cache.count(vertices)) return cache[vertices] ? &*cache[vertices] : nullptr;
  cache[vertices] = std::nullopt;
  std::optional<BenchPoses> h = HorsePoses(10, vertices);
  if (!h) return nullptr;
  RealSet r;
  r.F = h->F;
  r.landmarks = h->poses;
  const std::vector<MatrixX3d> blends = Blends(h->poses, 1000, 3);
  r.shapes = NormalizedShapes(blends, *FitBoundingBox(blends));
  cache[vertices] = std::move(r);
  return &*cache[vertices];
}

// Args: vertices, ARAPReg (0 off, 1 four probes). Iterations fixed: every rank takes the same
// steps.
void BM_ShardedStep(benchmark::State& state) {
  const RealSet* r = GetRealSet(static_cast<int>(state.range(0)));
  if (!r) {
    state.SkipWithError("../shared/data/horse-poses is not present");
    return;
  }
  SetTorchThreads(1);
  TrainOptions t;
  if (state.range(1) == 0) t.sigma = 0;
  Vae vae = SeededVae(r->shapes.size(1));
  vae->train();
  VaeStepper stepper(vae, r->F, t, WeightType::kCotangentClamped);
  std::mt19937 rng(1);
  int64_t at = 0;
  auto batch = [&] {
    if (at + 16 > 1000) at = 0;
    at += 16;
    return r->shapes.slice(0, at - 16, at);
  };
  const int shards = world->size();
  for (int i = 0; i < 3; ++i) (void)stepper.StepSharded(batch(), &rng, *world, shards, false);
  double fixed = 0, reduce = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const torch::Tensor x = batch();
    state.ResumeTiming();
    Result<StepLosses> l = stepper.StepSharded(x, &rng, *world, shards, false);
    if (!l.ok()) {
      state.SkipWithError(l.status().message().c_str());
      return;
    }
    fixed += l->seconds_fixed_point;
    reduce += l->seconds_allreduce;
  }
  int64_t weights = 0;
  for (const torch::Tensor& p : vae->parameters()) weights += p.numel();
  const double steps = static_cast<double>(state.iterations());
  state.counters["steps_per_s"] = benchmark::Counter(steps, benchmark::Counter::kIsRate);
  state.counters["allreduce_MB"] = 8.0 * static_cast<double>(weights) / 1e6;
  state.counters["weights"] = static_cast<double>(weights);
  state.counters["fixed_point_ms"] = 1e3 * fixed / steps;
  state.counters["allreduce_ms"] = 1e3 * reduce / steps;
  state.SetLabel("horse N=" + std::to_string(vae->options().num_vertices) + ", " +
                 (state.range(1) ? "ARAPReg 4 probes" : "no ARAPReg") + ", " +
                 std::to_string(world->size()) + " rank(s) x 1 thread, " + std::to_string(weights) +
                 " weights");
}
BENCHMARK(BM_ShardedStep)
    ->Args({1000, 0})
    ->Args({1000, 1})
    ->Iterations(40)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ShardedStep)->Args({7000, 1})->Iterations(8)->Unit(benchmark::kMillisecond);

struct ExploreFixture {
  ShapeVae vae;
  CosineSet set{1};
  std::vector<MatrixX3d> seeds;
};
const ExploreFixture* GetExplore(int vertices) {
  static std::map<int, std::unique_ptr<ExploreFixture>> cache;
  if (cache.count(vertices)) return cache[vertices].get();
  cache[vertices] = nullptr;
  std::optional<BenchPoses> h = HorsePoses(5, vertices);
  if (!h) return nullptr;
  auto f = std::make_unique<ExploreFixture>();
  const int n = static_cast<int>(h->poses[0].rows());
  // Rank 0 trains; every rank decodes the same bytes.
  std::string bytes;
  if (world->is_root()) {
    f->vae = *ShapeVae::Create(VaeOptions{}, h->F, n, *FitBoundingBox(h->poses), 1);
    TrainOptions t;
    t.epochs = 100;
    t.patience = 0;
    t.threads = 1;
    (void)f->vae.Train(h->poses, t);
    bytes = *f->vae.ToBytes();
  }
  if (!world->Broadcast(&bytes).ok()) return nullptr;
  f->vae = *ShapeVae::FromBytes(bytes, "rank 0's model");
  f->set = CosineSet(n);
  for (const MatrixX3d& P : h->poses) f->set.Add(f->vae.normalization().Apply(P));
  f->seeds = h->poses;
  cache[vertices] = std::move(f);
  return cache[vertices].get();
}

// Args: vertices.
void BM_ExploreBlock(benchmark::State& state) {
  const ExploreFixture* f = GetExplore(static_cast<int>(state.range(0)));
  if (!f) {
    state.SkipWithError("../shared/data/horse-poses is not present");
    return;
  }
  SetTorchThreads(1);
  const int ranks = world->size(), per_rank = 4, block = per_rank * ranks;
  uint64_t round = 0;
  for (auto _ : state) {
    ++round;
    ByteWriter mine;
    for (int i = world->rank(); i < block; i += ranks) {
      const SeedResult r = ExploreSeed(f->vae, f->seeds[i % f->seeds.size()], f->set,
                                       AugmentOptions{}, MixSeed(1, round, i));
      mine.Put<int32_t>(i);
      WriteSeedResult(r, &mine);
    }
    std::vector<std::string> all;
    if (!world->Gather(mine.bytes(), &all).ok()) {
      state.SkipWithError("gather failed");
      return;
    }
  }
  state.counters["seeds_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * block), benchmark::Counter::kIsRate);
  state.SetLabel("horse N=" + std::to_string(f->seeds[0].rows()) + ", " + std::to_string(ranks) +
                 " rank(s) x 1 thread, " + std::to_string(block) + " seeds per block");
}
BENCHMARK(BM_ExploreBlock)
    ->Arg(1000)
    ->Arg(7000)
    ->Iterations(3)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// MMR's cost against a large set: the max cosine of a seed's 3 candidates over `set` shapes of
// N vertices (one matrix product, as ExploreSeed does). Args: vertices, set size.
void BM_MmrAgainstSet(benchmark::State& state) {
  const RealSet* r = GetRealSet(static_cast<int>(state.range(0)));
  if (!r) {
    state.SkipWithError("../shared/data/horse-poses is not present");
    return;
  }
  const int n = static_cast<int>(r->landmarks[0].rows()), size = static_cast<int>(state.range(1));
  CosineSet set(n);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.01);
  for (int i = 0; i < size; ++i) {
    MatrixX3d X = r->landmarks[i % r->landmarks.size()];
    X(i % n, i % 3) += noise(rng);
    set.Add(X);
  }
  const std::vector<MatrixX3d> queries(r->landmarks.begin(), r->landmarks.begin() + 3);
  for (auto _ : state) benchmark::DoNotOptimize(set.MaxCosine(queries));
  state.SetLabel("horse N=" + std::to_string(n) + ", set " + std::to_string(size) +
                 ", 3 candidates");
}
BENCHMARK(BM_MmrAgainstSet)->Args({7000, 2000})->Iterations(5)->Unit(benchmark::kMillisecond);

// Rank 0's serial part of a round, per accepted seed: the shape file (OBJ, 17 significant
// digits, atomic) as the run writes it. Args: vertices.
void BM_CommitShape(benchmark::State& state) {
  const RealSet* r = GetRealSet(static_cast<int>(state.range(0)));
  if (!r) {
    state.SkipWithError("../shared/data/horse-poses is not present");
    return;
  }
  const std::string file = std::filesystem::temp_directory_path().string() + "/bench_mpi_" +
                           std::to_string(world->rank()) + ".obj";
  for (auto _ : state)
    if (!WriteMesh(file, {r->landmarks[0], r->F}).ok()) state.SkipWithError("write failed");
  std::filesystem::remove(file);
  state.SetLabel("horse N=" + std::to_string(r->landmarks[0].rows()));
}
BENCHMARK(BM_CommitShape)->Arg(1000)->Arg(7000)->Iterations(20)->Unit(benchmark::kMillisecond);

// Rank > 0: runs every benchmark (its collectives), prints nothing.
class Silent : public benchmark::BenchmarkReporter {
 public:
  bool ReportContext(const Context&) override { return true; }
  void ReportRuns(const std::vector<Run>&) override {}
};

}  // namespace
}  // namespace glass

int main(int argc, char** argv) {
  glass::ConfigureProcess();
  std::unique_ptr<glass::MpiSession> mpi;
  if (glass::LaunchedByMpi()) {
    auto s = glass::MpiSession::Start(&argc, &argv, 600.0);
    if (!s.ok()) {
      std::fprintf(stderr, "bench_mpi: %s\n", s.status().message().c_str());
      return 2;
    }
    mpi = std::move(s).value();
    glass::world = &mpi->world();
  }
  benchmark::Initialize(&argc, argv);
  if (glass::world->is_root()) {
    benchmark::RunSpecifiedBenchmarks();
  } else {
    glass::Silent silent;
    benchmark::RunSpecifiedBenchmarks(&silent);
  }
  benchmark::Shutdown();
  return 0;
}
