// Interpolation, extrapolation and keyframe-sequence metrics on a small trained VAE.
#include <gtest/gtest.h>

#include "eval/latent_metrics.h"
#include "eval/metrics.h"
#include "io/normalization.h"
#include "test_util.h"
#include "vae_test_util.h"

namespace glass {
namespace {

using Trained = test::TrainedTube;  // bent tubes at 0, 0.2, …, 1.0 rad
const Trained& Model() {
  static const Trained t = test::TrainTubeVae({0.0, 0.2, 0.4, 0.6, 0.8, 1.0}, 4, 200, 2);
  return t;
}

TEST(InterpolationScores, EveryPairWithFiniteNonNegativeScores) {
  const Trained& m = Model();
  const std::vector<MatrixX3d> landmarks = {m.poses[0], m.poses[2], m.poses[5]};
  InterpolationOptions o;
  o.dense_steps = 200;
  Result<InterpolationMetrics> r = InterpolationScores(m.vae, landmarks, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->pairs, 3);
  EXPECT_GE(r->frame_std, 0.0);
  EXPECT_GT(r->arap, 0.0);
  EXPECT_TRUE(std::isfinite(r->arap));
  EXPECT_GT(r->smoothness, 0.0);
  // Extrapolating beyond the endpoints leaves the training data: higher energy than between.
  o.extrapolate = true;
  Result<InterpolationMetrics> e = InterpolationScores(m.vae, landmarks, o);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->pairs, 3);
  EXPECT_GT(e->arap, r->arap);
}

// By hand: decode the code means, the mean vertex distance over each pose's bounding-box diagonal;
// a pose moved by a known offset raises its error by at most that offset.
TEST(LandmarkReconstruction, IsTheMeanVertexErrorOverTheDiagonal) {
  const Trained& m = Model();
  const std::vector<MatrixX3d> poses = {m.poses[1], m.poses[4]};
  Result<std::vector<double>> r = LandmarkReconstruction(m.vae, poses);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  const std::vector<MatrixX3d> decoded = m.vae.Decode(*m.vae.Encode(poses));
  for (int k = 0; k < 2; ++k) {
    const MatrixX3d& P = poses[k];
    const double diag = BoundingBoxDiagonal(P);
    double sum = 0;
    for (Eigen::Index i = 0; i < P.rows(); ++i) sum += (decoded[k].row(i) - P.row(i)).norm();
    EXPECT_NEAR((*r)[k], sum / P.rows() / diag, 1e-12);
    EXPECT_GT((*r)[k], 0.0);
  }
  // Zero-size input is an error, not a division by zero.
  const MatrixX3d flat = MatrixX3d::Zero(m.poses[0].rows(), 3);
  EXPECT_FALSE(LandmarkReconstruction(m.vae, {flat}).ok());
}

TEST(InterpolationScores, RejectsTooFewLandmarksAndWrongSizes) {
  const Trained& m = Model();
  EXPECT_FALSE(InterpolationScores(m.vae, {m.poses[0]}).ok());
  EXPECT_FALSE(InterpolationScores(m.vae, {m.poses[0], m.poses[1].topRows(40)}).ok());
}

TEST(SequenceScores, PredictsTheFramesBetweenKeyframes) {
  const Trained& m = Model();
  // Keyframes 0, 2, 5 of the six poses: frames 1, 3, 4 are predicted.
  Result<SequenceMetrics> r = SequenceScores(m.vae, m.poses, {0, 2, 5});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->excluded, 3);
  EXPECT_GT(r->interpolation_error, 0.0);
  EXPECT_GT(r->reconstruction_error, 0.0);
  EXPECT_LT(r->reconstruction_error, 0.05);  // a trained model reconstructs within 5% of the box
  // Interpolating codes cannot beat encoding the true frame on average by much; both are small.
  EXPECT_LT(r->interpolation_error, 0.1);
}

TEST(SequenceScores, RejectsBadKeyframes) {
  const Trained& m = Model();
  EXPECT_FALSE(SequenceScores(m.vae, m.poses, {0}).ok());
  EXPECT_FALSE(SequenceScores(m.vae, m.poses, {2, 1}).ok());
  EXPECT_FALSE(SequenceScores(m.vae, m.poses, {0, 6}).ok());
  EXPECT_FALSE(SequenceScores(m.vae, m.poses, {0, 1, 2, 3, 4, 5}).ok());  // nothing between
}

}  // namespace
}  // namespace glass
