#include "vae_test_util.h"

#include <gtest/gtest.h>

#include "io/normalization.h"
#include "test_util.h"

namespace glass::test {

TrainedTube TrainTubeVae(const std::vector<double>& angles, int latent, int epochs, int64_t seed,
                         int64_t train_seed) {
  TrainedTube t{MatrixX3i(), {}, ShapeVae()};
  t.poses = BentTubePoses(angles, 10, 8, &t.F);
  VaeOptions o;
  o.latent_dim = latent;
  o.encoder_hidden = {64};
  o.decoder_hidden = {64, 128};
  t.vae = *ShapeVae::Create(o, t.F, 80, *FitBoundingBox(t.poses), seed);
  TrainOptions train;
  train.epochs = epochs;
  train.batch_size = static_cast<int>(angles.size());
  train.patience = 0;
  train.seed = train_seed;
  train.threads = 1;
  EXPECT_TRUE(t.vae.Train(t.poses, train).ok());
  return t;
}

}  // namespace glass::test
