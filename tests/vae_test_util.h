// A small seeded VAE trained on bent tubes: the fixture of the tests that need a trained model.
#pragma once

#include <vector>

#include "common/mesh.h"
#include "vae/shape_vae.h"

namespace glass::test {

struct TrainedTube {
  MatrixX3i F;
  std::vector<MatrixX3d> poses;  // BentTubePoses(angles, 10 rings, 8 per ring): 80 vertices
  ShapeVae vae;
};

// K = latent, encoder {64}, decoder {64, 128}, weights from `seed`; trained `epochs` epochs
// (no early stopping, one batch of all poses, one thread, training seed `train_seed`, σ default).
TrainedTube TrainTubeVae(const std::vector<double>& angles, int latent, int epochs, int64_t seed,
                         int64_t train_seed = 0);

}  // namespace glass::test
