// Latent-space HMC (the Deep-MCMC baseline) on a small trained VAE.
#include <gtest/gtest.h>

#include "eval/mcmc.h"
#include "test_util.h"
#include "vae_test_util.h"

namespace glass {
namespace {

const test::TrainedTube& Model() {
  static const test::TrainedTube t = test::TrainTubeVae({0.0, 0.3, 0.6, 0.9}, 4, 200, 6);
  return t;
}

HmcOptions Small() {
  HmcOptions o;
  o.samples = 60;
  o.chains = 6;
  o.burn_in = 20;
  o.leapfrog_steps = 5;
  o.seed = 3;
  return o;
}

TEST(LatentHmc, KeepsTheRequestedCodesReproducibly) {
  const test::TrainedTube& m = Model();
  int calls = 0, last_total = 0;
  Result<HmcResult> r = LatentHmc(m.vae, m.poses, Small(), [&](int done, int total) {
    ++calls;
    last_total = total;
    EXPECT_LE(done, total);
  });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->codes.rows(), 60);
  EXPECT_EQ(r->codes.cols(), 4);
  EXPECT_TRUE(r->codes.allFinite());
  EXPECT_EQ(calls, last_total);
  EXPECT_EQ(last_total, 20 + 10);  // burn-in + ⌈60 / 6⌉ transitions
  EXPECT_GT(r->acceptance, 0.2);
  EXPECT_LT(r->acceptance, 1.0);
  // The chains move: not every kept code is its chain's start.
  EXPECT_GT((r->codes.row(0) - r->codes.row(54)).norm(), 0.0);
  Result<HmcResult> again = LatentHmc(m.vae, m.poses, Small());
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->codes, r->codes);
}

// The energy term does its job: the kept codes decode to lower ARAP energy than codes drawn
// from the prior alone at the same scale.
TEST(LatentHmc, SamplesLowerEnergyThanThePrior) {
  const test::TrainedTube& m = Model();
  HmcOptions o = Small();
  o.temperature = 1e-4;
  Result<HmcResult> r = LatentHmc(m.vae, m.poses, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Eigen::VectorXd prior =
      *m.vae.LatentEnergy(m.vae.SampleCodes(60, 4, o.prior_scale), m.poses);
  const Eigen::VectorXd at_landmarks = *m.vae.LatentEnergy(*m.vae.Encode(m.poses), m.poses);
  std::printf("mean relative energy: HMC %.3e, prior samples %.3e, landmark codes %.3e\n",
              r->mean_energy, prior.mean(), at_landmarks.mean());
  EXPECT_NEAR(r->mean_energy, m.vae.LatentEnergy(r->codes, m.poses)->mean(),
              1e-6 * r->mean_energy);  // float decodes of other batch sizes
  EXPECT_LT(r->mean_energy, 0.95 * prior.mean());
  EXPECT_LT(r->mean_energy, at_landmarks.mean());
}

TEST(LatentHmc, RaisedStopFlagEndsSamplingAtOnce) {
  const test::TrainedTube& m = Model();
  std::atomic<bool> stop{false};
  int calls = 0;
  Result<HmcResult> r = LatentHmc(
      m.vae, m.poses, Small(), [&](int, int) { stop = ++calls == 3; }, &stop);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->interrupted);
  EXPECT_EQ(calls, 3);
}

TEST(LatentHmcBadInput, EachBadOptionAndNoLandmarks) {
  const test::TrainedTube& m = Model();
  const std::vector<std::pair<std::function<void(HmcOptions*)>, std::string>> cases = {
      {[](HmcOptions* o) { o->samples = 0; }, "samples"},
      {[](HmcOptions* o) { o->chains = 0; }, "chains"},
      {[](HmcOptions* o) { o->thin = 0; }, "thin"},
      {[](HmcOptions* o) { o->leapfrog_steps = 0; }, "leapfrog_steps"},
      {[](HmcOptions* o) { o->step_size = 0; }, "step_size"},
      {[](HmcOptions* o) { o->temperature = -1; }, "temperature"},
      {[](HmcOptions* o) { o->prior_scale = 0; }, "prior_scale"},
      {[](HmcOptions* o) { o->target_accept = 1; }, "target_accept"}};
  for (const auto& [mutate, name] : cases) {
    HmcOptions o = Small();
    mutate(&o);
    Result<HmcResult> r = LatentHmc(m.vae, m.poses, o);
    ASSERT_FALSE(r.ok()) << name;
    EXPECT_NE(r.status().message().find(name), std::string::npos) << r.status().message();
  }
  EXPECT_FALSE(LatentHmc(m.vae, {}, Small()).ok());
  EXPECT_FALSE(LatentHmc(m.vae, {MatrixX3d::Zero(5, 3)}, Small()).ok());
}

}  // namespace
}  // namespace glass
