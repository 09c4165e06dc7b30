// Real poses for the benchmarks: horse-poses from ../shared/data decimated to a vertex count,
// shared by bench_vae and bench_augment. Absent data gives nullopt (the benchmark then skips).
#pragma once

#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "io/dataset.h"
#include "resolution/decimate.h"

namespace glass {

struct BenchPoses {
  MatrixX3i F;                   // #F×3 faces at the working resolution
  std::vector<MatrixX3d> poses;  // each #V×3, the input's units
};

// horse-poses/1.obj … count.obj decimated to `vertices` (the first pose's decimation applied to
// all, as glass augment does).
inline std::optional<BenchPoses> HorsePoses(int count, int vertices) {
  const std::string dir = GLASS_SOURCE_DIR "/../shared/data/horse-poses";
  if (!std::filesystem::exists(dir)) return std::nullopt;
  std::vector<std::string> files;
  for (int i = 1; i <= count; ++i) files.push_back(dir + "/" + std::to_string(i) + ".obj");
  Result<Dataset> d = LoadDatasetFiles(files);
  if (!d.ok()) return std::nullopt;
  DecimationOptions o;
  o.target_vertices = vertices;
  Result<Decimation> dec = DecimateKeepingVertices(d->mesh(0), o);
  if (!dec.ok()) return std::nullopt;
  BenchPoses b;
  b.F = dec->low.F;
  for (const MatrixX3d& P : d->poses) b.poses.push_back(RestrictToSubset(P, dec->to_original));
  return b;
}

// `count` seeded blends (1 − t) P_a + t P_b of two different poses a ≠ b, t ~ U(0, 1): a
// training set of real shapes for the VAE benchmarks.
inline std::vector<MatrixX3d> Blends(const std::vector<MatrixX3d>& poses, int count,
                                     uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(poses.size()) - 1);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<MatrixX3d> out;
  for (int i = 0; i < count; ++i) {
    const int a = pick(rng);
    int b = pick(rng);
    while (b == a) b = pick(rng);
    const double t = u(rng);
    out.push_back((1 - t) * poses[a] + t * poses[b]);
  }
  return out;
}

}  // namespace glass
