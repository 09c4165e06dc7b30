// Torch-side helpers of the VAE benchmarks (bench_vae, bench_mpi, arapreg_estimators).
#pragma once

#include <torch/torch.h>

#include <cstring>
#include <vector>

#include "common/mesh.h"
#include "io/normalization.h"
#include "vae/model.h"

namespace glass {

// `poses` (each #V×3, data units) normalised by `norm` as one (S, V, 3) float tensor, the
// stepper's input (ShapeVae::Train normalises the same way).
inline torch::Tensor NormalizedShapes(const std::vector<MatrixX3d>& poses,
                                      const Normalization& norm) {
  const int64_t S = static_cast<int64_t>(poses.size()), n = poses.empty() ? 0 : poses[0].rows();
  torch::Tensor t = torch::empty({S, n, 3}, torch::kDouble);
  for (int64_t i = 0; i < S; ++i) {
    const MatrixX3d P = norm.Apply(poses[i]);
    std::memcpy(t[i].data_ptr<double>(), P.data(), sizeof(double) * n * 3);
  }
  return t.to(torch::kFloat);
}

// The default architecture for `vertices` vertices, its weights from torch's global generator
// seeded with 1: the model every training-step benchmark starts from.
inline Vae SeededVae(int64_t vertices) {
  torch::manual_seed(1);
  VaeOptions vo;
  vo.num_vertices = vertices;
  return Vae(vo);
}

}  // namespace glass
