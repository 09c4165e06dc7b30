// Evaluation benchmarks (issue 6): coverage of a holdout by a generated set, 1000 vertices, with
// sets of 500 and 2000 shapes (issue target: 2000 × 2000 in seconds), on 1 and 2 threads; mesh
// smoothness of one shape; coverage with rigid alignment.
//
//   build/bench/bench_eval
//
// Shapes: the five tentacle poses (994 vertices) under seeded noise of 1% of the radius, so
// nearest neighbours are close but not trivial, as in a real augmented set.
#include <benchmark/benchmark.h>

#include <random>

#include "eval/metrics.h"
#include "shapes/tentacle.h"

namespace glass {
namespace {

std::vector<MatrixX3d> Noisy(const PoseSet& set, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 0.01);
  std::vector<MatrixX3d> out;
  for (int i = 0; i < count; ++i) {
    MatrixX3d X = set.poses[i % set.poses.size()];
    for (Eigen::Index k = 0; k < X.size(); ++k) X.data()[k] += n(rng);
    out.push_back(X);
  }
  return out;
}

// Args: holdout size, generated size, threads, alignment (0 none, 1 rigid: every pair its own
// rotation, no first guess; at the sizes of a compare's horse split, 48 gallop frames).
void BM_Coverage(benchmark::State& state) {
  const PoseSet set = TentaclePoses(62, 16);
  const std::vector<MatrixX3d> holdout = Noisy(set, static_cast<int>(state.range(0)), 1);
  const std::vector<MatrixX3d> generated = Noisy(set, static_cast<int>(state.range(1)), 2);
  const Alignment alignment = state.range(3) ? Alignment::kRigid : Alignment::kNone;
  for (auto _ : state)
    benchmark::DoNotOptimize(
        Coverage(holdout, generated, static_cast<int>(state.range(2)), alignment));
  state.SetLabel("N=994, " + std::to_string(state.range(0)) + " x " +
                 std::to_string(state.range(1)) + ", " + std::to_string(state.range(2)) +
                 " threads" + (state.range(3) ? ", rigid" : ""));
}
BENCHMARK(BM_Coverage)
    ->Args({500, 2000, 2, 0})
    ->Args({2000, 2000, 1, 0})
    ->Args({2000, 2000, 2, 0})
    ->Args({48, 2000, 1, 1})
    ->Args({48, 2000, 2, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

void BM_MeshSmoothness(benchmark::State& state) {
  const PoseSet set = TentaclePoses(62, 16);
  for (auto _ : state) benchmark::DoNotOptimize(MeshSmoothness(set.poses[3], set.F));
  state.SetLabel("N=994");
}
BENCHMARK(BM_MeshSmoothness)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace glass

BENCHMARK_MAIN();
