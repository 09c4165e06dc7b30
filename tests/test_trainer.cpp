// Training: it learns real poses, the energy term does what it is for, runs are reproducible,
// and failures (NaN, interrupts, bad options) are reported and leave a usable model.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "io/dataset.h"
#include "resolution/decimate.h"
#include "solvers/arap_energy.h"
#include "test_util.h"
#include "thread_comm.h"
#include "vae/shape_vae.h"
#include "vae/trainer.h"

namespace glass {
namespace {

// The first `count` horse poses decimated to `vertices` (one vertex subset for all).
bool HorsePoses(int count, int vertices, std::vector<MatrixX3d>* poses, MatrixX3i* F) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) return false;
  Result<Dataset> d = LoadDataset(dir + "/horse-poses");
  EXPECT_TRUE(d.ok()) << d.status().message();
  DecimationOptions o;
  o.target_vertices = vertices;
  Result<Decimation> dec = DecimateKeepingVertices(d->mesh(0), o);
  EXPECT_TRUE(dec.ok()) << dec.status().message();
  *F = dec->low.F;
  for (int k = 0; k < count; ++k) poses->push_back(RestrictToSubset(d->poses[k], dec->to_original));
  return true;
}

VaeOptions Small() {
  VaeOptions o;
  o.latent_dim = 8;
  o.encoder_hidden = {128, 64};
  o.decoder_hidden = {64, 256};
  return o;
}

ShapeVae Make(const std::vector<MatrixX3d>& poses, const MatrixX3i& F, const VaeOptions& o,
              int64_t seed = 0) {
  Result<ShapeVae> m =
      ShapeVae::Create(o, F, static_cast<int>(poses[0].rows()), *FitBoundingBox(poses), seed);
  EXPECT_TRUE(m.ok()) << m.status().message();
  return *m;
}

// Bent-tube poses (12 rings × 10) and a fresh small model on them.
struct Tube {
  MatrixX3i F;
  std::vector<MatrixX3d> poses;
  ShapeVae model;
};
Tube MakeTube(const std::vector<double>& angles) {
  Tube t;
  t.poses = test::BentTubePoses(angles, 12, 10, &t.F);
  t.model = Make(t.poses, t.F, Small());
  return t;
}

// Mean relative ARAP energy of decoded samples, each against its nearest training pose.
double SampleEnergy(const ShapeVae& m, const std::vector<MatrixX3d>& poses, const MatrixX3i& F) {
  const std::vector<MatrixX3d> samples = m.Decode(m.SampleCodes(32, 11));
  double sum = 0;
  for (const MatrixX3d& X : samples) {
    size_t best = 0;
    for (size_t p = 1; p < poses.size(); ++p)
      if ((poses[p] - X).squaredNorm() < (poses[best] - X).squaredNorm()) best = p;
    sum += ArapEnergy(poses[best], F).RelativeValue(X);
  }
  return sum / samples.size();
}

double Reconstruction(const ShapeVae& m, const std::vector<MatrixX3d>& poses) {
  const std::vector<MatrixX3d> rec = m.DecodeNormalized(*m.Encode(poses));
  double mse = 0;
  for (size_t p = 0; p < poses.size(); ++p)
    mse += (rec[p] - m.normalization().Apply(poses[p])).squaredNorm() / (3.0 * poses[p].rows());
  return mse / poses.size();
}

TEST(Trainer, LearnsFiveRealPosesBelowTheMeasuredBound) {
  std::vector<MatrixX3d> poses;
  MatrixX3i F;
  if (!HorsePoses(5, 400, &poses, &F)) GTEST_SKIP() << "../shared/data absent";
  ShapeVae m = Make(poses, F, Small());
  const double before = Reconstruction(m, poses);
  TrainOptions t;
  t.epochs = 800;
  t.sigma = 0;
  t.patience = 0;
  Result<TrainSummary> r = m.Train(poses, t);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const double after = Reconstruction(m, poses);
  std::printf("reconstruction MSE (unit-diagonal units): %.3e before, %.3e after %d epochs\n",
              before, after, r->epochs_run);
  EXPECT_LT(after, 0.05 * before);
  // Measured 3.3e-4 (seed 0, 2.2e-2 untrained): RMS error 1.8% of the bounding-box diagonal. The
  // bound leaves 3x headroom for other BLAS builds.
  EXPECT_LT(after, 1e-3);
}

TEST(Trainer, EnergyTermLowersTheEnergyOfSamples) {
  std::vector<MatrixX3d> poses;
  MatrixX3i F;
  if (!HorsePoses(5, 400, &poses, &F)) GTEST_SKIP() << "../shared/data absent";
  double energy[2];
  for (int with : {0, 1}) {
    ShapeVae m = Make(poses, F, Small());
    TrainOptions t;
    t.epochs = 300;
    t.sigma = with ? 1e-2 : 0.0;
    ASSERT_TRUE(m.Train(poses, t).ok());
    energy[with] = SampleEnergy(m, poses, F);
  }
  std::printf("mean relative ARAP energy of 32 samples: %.3e (sigma 0), %.3e (sigma 1e-2)\n",
              energy[0], energy[1]);
  EXPECT_LT(energy[1], 0.5 * energy[0]);
}

TEST(Trainer, OneSeedGivesIdenticalWeights) {
  MatrixX3i F;
  const std::vector<MatrixX3d> poses = test::BentTubePoses({0.0, 0.3, 0.6, 0.9}, 12, 10, &F);
  std::vector<std::string> files;
  for (int run = 0; run < 2; ++run) {
    ShapeVae m = Make(poses, F, Small(), 42);
    TrainOptions t;
    t.epochs = 5;
    t.batch_size = 3;
    t.sigma = 1e-3;
    t.seed = 42;
    ASSERT_TRUE(m.Train(poses, t).ok());
    files.push_back(test::TempDir() + "/m.pt");
    ASSERT_TRUE(m.Save(files.back()).ok());
  }
  Result<ShapeVae> a = ShapeVae::Load(files[0]), b = ShapeVae::Load(files[1]);
  const Eigen::MatrixXd Z = a->SampleCodes(5, 1);
  const std::vector<MatrixX3d> da = a->Decode(Z), db = b->Decode(Z);
  for (size_t i = 0; i < da.size(); ++i) EXPECT_EQ(da[i], db[i]);  // bit-identical
  // And a different seed gives different weights.
  ShapeVae c = Make(poses, F, Small(), 43);
  TrainOptions t;
  t.epochs = 5;
  t.seed = 43;
  ASSERT_TRUE(c.Train(poses, t).ok());
  EXPECT_NE(c.Decode(Z)[0], da[0]);
}

// `run(comm, model, rank)` on `ranks` in-process ranks, each with its own model from `make`
// (made before the rank threads start: creation seeds torch's global generator); each rank's
// result.
template <class T>
std::vector<T> OnRanks(int ranks, const std::function<ShapeVae()>& make,
                       const std::function<T(const Comm&, ShapeVae, int)>& run) {
  std::vector<ShapeVae> models;
  for (int rank = 0; rank < ranks; ++rank) models.push_back(make());
  std::vector<T> out(ranks);
  test::ThreadGroup group(ranks);
  group.Run([&](int rank) { out[rank] = run(group.comm(rank), models[rank], rank); });
  return out;
}

// Data-parallel training (TrainOptions::micro_batches): S fixed shards, summed exactly, give
// the same weights on 1, 2 and 3 ranks (here in-process ranks; mpirun in test_cli_mpi).
TEST(TrainerSharded, FixedShardsGiveTheSameWeightsForEveryRankCount) {
  MatrixX3i F;
  const std::vector<MatrixX3d> poses =
      test::BentTubePoses({0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2}, 12, 10, &F);
  TrainOptions t;
  t.epochs = 4;
  t.batch_size = 5;  // batches of 5 and 2: shards of 1–2 rows and an empty-ish last batch
  t.sigma = 1e-3;
  t.seed = 7;
  t.threads = 1;
  t.micro_batches = 4;
  auto bytes_of = [&](const Comm& comm, ShapeVae m) {
    Result<TrainSummary> s = m.Train(poses, t, {}, "", nullptr, {}, {}, &comm);
    EXPECT_TRUE(s.ok()) << s.status().message();
    Result<std::string> b = m.ToBytes();
    EXPECT_TRUE(b.ok());
    return b.ok() ? *b : std::string();
  };
  const std::string one = bytes_of(SelfComm(), Make(poses, F, Small(), 11));
  for (int ranks : {2, 3}) {
    const std::vector<std::string> got = OnRanks<std::string>(
        ranks, [&] { return Make(poses, F, Small(), 11); },
        [&](const Comm& comm, ShapeVae m, int) { return bytes_of(comm, m); });
    for (int rank = 0; rank < ranks; ++rank)
      EXPECT_TRUE(got[rank] == one) << ranks << " ranks, rank " << rank << ": other weights";
  }
  // Negative control: other shards round differently, so the comparison above can fail.
  t.micro_batches = 2;
  EXPECT_FALSE(bytes_of(SelfComm(), Make(poses, F, Small(), 11)) == one);
}

// Rank 0's hold-off and the anchors it names behind reach every rank: on 2 ranks each ends with
// the one-process run's weights and anchor copies (the other ranks pass no callbacks).
TEST(TrainerSharded, BoostedAnchorsAreTheSameOnEveryRank) {
  MatrixX3i F;
  const std::vector<MatrixX3d> poses =
      test::BentTubePoses({1.2, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0}, 12, 10, &F);
  TrainOptions t;
  t.epochs = 9;
  t.batch_size = 4;
  t.patience = 2;
  t.min_improvement = 0.9;  // every window of 2 epochs is a plateau
  t.anchors = 2;
  t.anchor_boost = 2;
  t.seed = 7;
  t.threads = 1;
  t.micro_batches = 2;
  auto train = [&](const Comm& comm, ShapeVae m, bool callbacks, TrainSummary* out) {
    std::function<bool()> wait;
    std::function<std::vector<int64_t>()> behind;
    if (callbacks) {
      wait = [] { return false; };
      behind = [] { return std::vector<int64_t>{1}; };
    }
    Result<TrainSummary> s = m.Train(poses, t, {}, "", nullptr, wait, behind, &comm);
    EXPECT_TRUE(s.ok()) << s.status().message();
    if (s.ok()) *out = *s;
    Result<std::string> b = m.ToBytes();
    return b.ok() ? *b : std::string();
  };
  TrainSummary alone;
  const std::string one = train(SelfComm(), Make(poses, F, Small(), 11), true, &alone);
  ASSERT_EQ(alone.anchor_weights.size(), 2u);
  EXPECT_EQ(alone.anchor_weights[0], 1);
  EXPECT_GT(alone.anchor_weights[1], 1) << "no held-off plateau boosted anchor 1";
  std::vector<TrainSummary> summaries(2);
  const std::vector<std::string> got = OnRanks<std::string>(
      2, [&] { return Make(poses, F, Small(), 11); },
      [&](const Comm& comm, ShapeVae m, int rank) {
        return train(comm, m, rank == 0, &summaries[rank]);
      });
  for (int rank = 0; rank < 2; ++rank) {
    EXPECT_TRUE(got[rank] == one) << "rank " << rank << ": other weights";
    EXPECT_EQ(summaries[rank].anchor_weights, alone.anchor_weights) << "rank " << rank;
  }
  // Negative control: without the boost the weights differ, so the comparison above can fail.
  t.anchor_boost = 1;
  TrainSummary plain;
  EXPECT_FALSE(train(SelfComm(), Make(poses, F, Small(), 11), true, &plain) == one);
}

// The sharded step computes the unsharded step's objective: the same loss terms from the same
// draws (the moments from sums instead of centred products: rounding only).
// With and without reconstruction weights (row 1 weighted 4, as a boosted anchor): the shards'
// terms add up to the unsharded step's, and the weights change the reconstruction term only
// (the batch moments and ARAPReg stay those of the rows given).
TEST(TrainerSharded, ShardedStepHasTheUnshardedLosses) {
  std::vector<StepLosses> by_weighting;  // the unsharded step's, unweighted then weighted
  for (bool weighted : {false, true}) {
    SCOPED_TRACE(weighted ? "weighted" : "unweighted");
    MatrixX3i F;
    const std::vector<MatrixX3d> poses =
        test::BentTubePoses({0.0, 0.3, 0.6, 0.9, 1.2, 1.5}, 12, 10, &F);
    VaeOptions o = Small();
    o.num_vertices = poses[0].rows();
    TrainOptions t;
    t.sigma = 1e-3;
    t.seed = 5;
    std::vector<StepLosses> l;
    for (int shards : {1, 3}) {
      torch::manual_seed(3);
      Vae vae(o);
      std::vector<torch::Tensor> xs;
      for (const MatrixX3d& P : poses)
        xs.push_back(torch::from_blob(const_cast<double*>(P.data()), {P.rows(), 3}, torch::kDouble)
                         .to(torch::kFloat));
      const torch::Tensor x = torch::stack(xs) / 4.0;
      VaeStepper stepper(vae, F, t, WeightType::kCotangentClamped);
      std::mt19937 rng(9);
      const torch::Tensor w =
          weighted ? torch::tensor({1.0, 4.0, 1.0, 1.0, 1.0, 1.0}, x.options()) : torch::Tensor();
      if (shards == 1) {
        l.push_back(stepper.Step(x, &rng, w));
      } else {
        Result<StepLosses> r = stepper.StepSharded(x, &rng, SelfComm(), shards, false, w);
        ASSERT_TRUE(r.ok()) << r.status().message();
        l.push_back(*r);
      }
    }
    EXPECT_NEAR(l[1].reconstruction, l[0].reconstruction, 1e-5 * l[0].reconstruction);
    EXPECT_NEAR(l[1].gaussian, l[0].gaussian, 1e-4 * l[0].gaussian);
    EXPECT_GT(l[0].energy, 0);
    EXPECT_NEAR(l[1].energy, l[0].energy, 1e-4 * l[0].energy);
    EXPECT_NEAR(l[1].total, l[0].total, 1e-4 * l[0].total);
    by_weighting.push_back(l[0]);
  }
  EXPECT_GT(std::abs(by_weighting[1].reconstruction - by_weighting[0].reconstruction),
            1e-3 * by_weighting[0].reconstruction);
  EXPECT_EQ(by_weighting[1].gaussian, by_weighting[0].gaussian);
  EXPECT_EQ(by_weighting[1].energy, by_weighting[0].energy);
}

TEST(TrainerBadInput, ShardsRefuseLimpAndBatchNorm) {
  MatrixX3i F;
  const std::vector<MatrixX3d> poses = test::BentTubePoses({0.0, 0.5, 1.0}, 12, 10, &F);
  TrainOptions t;
  t.epochs = 1;
  t.micro_batches = 2;
  t.limp_weight = 0.1;
  ShapeVae m = Make(poses, F, Small());
  Result<TrainSummary> r = m.Train(poses, t);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("limp_weight"), std::string::npos) << r.status().message();
  VaeOptions point = Small();
  point.architecture = VaeArchitecture::kPointMlp;
  ShapeVae p = Make(poses, F, point);
  t.limp_weight = 0;
  r = p.Train(poses, t);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("batch norm"), std::string::npos) << r.status().message();
  t.micro_batches = -1;
  EXPECT_FALSE(m.Train(poses, t).ok());
}

// LIMP-ARAP: the segment energy term lowers the ARAP energy of decoded midpoints between the
// training poses' codes (the quantity it penalises), measured with the foundation's energy.
TEST(Trainer, LimpTermLowersTheEnergyOfSegmentMidpoints) {
  MatrixX3i F;
  const std::vector<MatrixX3d> poses = test::BentTubePoses({0.0, 0.5, 1.0, 1.5}, 12, 10, &F);
  double energy[2];
  for (int with : {0, 1}) {
    ShapeVae m = Make(poses, F, Small());
    TrainOptions t;
    t.epochs = 300;
    t.sigma = 0;
    t.patience = 0;
    t.limp_weight = with ? 10.0 : 0.0;
    Result<TrainSummary> r = m.Train(poses, t);
    ASSERT_TRUE(r.ok()) << r.status().message();
    if (with) {
      EXPECT_GT(r->last.limp, 0.0);
    }
    const Eigen::MatrixXd Z = *m.Encode(poses);
    double sum = 0;
    int count = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const MatrixX3d mid = m.Decode((0.5 * (Z.row(a) + Z.row(b))))[0];
        const std::vector<MatrixX3d> ends = m.Decode(Z.row(a));
        const std::vector<MatrixX3d> endb = m.Decode(Z.row(b));
        sum += 0.5 * (ArapEnergy(ends[0], F).RelativeValue(mid) +
                      ArapEnergy(endb[0], F).RelativeValue(mid));
        ++count;
      }
    energy[with] = sum / count;
  }
  std::printf("mean relative ARAP energy of code midpoints: %.3e (no LIMP), %.3e (LIMP 10)\n",
              energy[0], energy[1]);
  EXPECT_LT(energy[1], 0.7 * energy[0]);
}

TEST(TrainerFailure, NanStopsAndKeepsTheLastGoodCheckpoint) {
  Tube tube = MakeTube({0.0, 0.4, 0.8});
  const std::vector<MatrixX3d>& poses = tube.poses;
  ShapeVae& m = tube.model;
  TrainOptions t;
  t.epochs = 200;
  t.learning_rate = 1e12;  // diverges within a few steps
  t.checkpoint_every = 1;
  const std::string path = test::TempDir() + "/m.pt";
  int last_epoch = 0;
  double last_total = 0;
  Result<TrainSummary> r = m.Train(
      poses, t,
      [&](const EpochReport& e) {
        last_epoch = e.epoch;
        last_total = e.total;
        return true;
      },
      path);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNumericalError);
  EXPECT_NE(r.status().message().find("non-finite"), std::string::npos) << r.status().message();
  EXPECT_NE(r.status().message().find("epoch " + std::to_string(last_epoch + 1)), std::string::npos)
      << r.status().message();
  ASSERT_GE(last_epoch, 1) << "the model must survive at least one epoch for this test";
  Result<ShapeVae> saved = ShapeVae::Load(path);
  ASSERT_TRUE(saved.ok()) << saved.status().message();
  EXPECT_EQ(saved->epochs_trained(), last_epoch);
  EXPECT_TRUE(std::isfinite(last_total)) << "the checkpointed epoch had finite losses";
  // The in-memory model was rolled back too.
  EXPECT_EQ(m.Decode(m.SampleCodes(1, 1))[0], saved->Decode(saved->SampleCodes(1, 1))[0]);
}

// Options under which every patience window is a plateau (patience 5: epochs 6, 11, 16, …).
TrainOptions PlateauOptions(int epochs) {
  TrainOptions t;
  t.epochs = epochs;
  t.learning_rate = 1e-12;  // nothing improves: only the sampling noise moves the loss
  t.patience = 5;
  t.min_improvement = 0.9;  // far beyond that noise
  return t;
}

TEST(Trainer, EarlyStoppingEndsOnAReconstructionPlateau) {
  Tube tube = MakeTube({0.0, 0.4, 0.8});
  const std::vector<MatrixX3d>& poses = tube.poses;
  ShapeVae& m = tube.model;
  const TrainOptions t = PlateauOptions(100);
  Result<TrainSummary> r = m.Train(poses, t);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->early_stopped);
  EXPECT_EQ(r->epochs_run, 6);  // epoch 1 sets the best, 2..6 do not improve it
}

// A plateau that may_stop_early holds off lowers Adam's rate by plateau_decay and restarts the
// patience (epochs 6, 11, 16 with patience 5); control: plateau_decay 1 keeps the rate.
TEST(Trainer, HeldOffPlateauLowersTheLearningRate) {
  for (const double decay : {0.5, 1.0}) {
    Tube tube = MakeTube({0.0, 0.4, 0.8});
    TrainOptions t = PlateauOptions(18);
    t.plateau_decay = decay;
    std::vector<double> rates;
    Result<TrainSummary> r = tube.model.Train(
        tube.poses, t,
        [&](const EpochReport& e) {
          rates.push_back(e.learning_rate);
          return true;
        },
        "", nullptr, [] { return false; });
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_FALSE(r->early_stopped);
    EXPECT_EQ(r->epochs_run, 18);
    ASSERT_EQ(rates.size(), 18u);
    const int decays = decay < 1 ? 3 : 0;
    EXPECT_EQ(r->rate_decays, decays);
    for (int e = 1; e <= 18; ++e) {
      const int before = decay < 1 ? (e > 6) + (e > 11) + (e > 16) : 0;
      EXPECT_EQ(rates[e - 1], 1e-12 * std::pow(0.5, before)) << "epoch " << e << " decay " << decay;
    }
  }
}

// Once a plateau was held off, may_stop_early is asked after every epoch, not only at the next
// plateau: saying yes on its second call ends the training at epoch 7 (patience 5: the first
// plateau is epoch 6), where waiting for the next plateau would have gone on to epoch 11.
TEST(Trainer, AfterAHeldOffPlateauEveryEpochMayStop) {
  Tube tube = MakeTube({0.0, 0.4, 0.8});
  TrainOptions t = PlateauOptions(18);
  t.plateau_decay = 0.5;
  int calls = 0;
  Result<TrainSummary> r =
      tube.model.Train(tube.poses, t, {}, "", nullptr, [&] { return ++calls >= 2; });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->early_stopped);
  EXPECT_EQ(r->epochs_run, 7);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(r->rate_decays, 1);
}

// After max_rate_decays halvings the next held-off plateau ends the training (epoch 16 here).
TEST(Trainer, HeldOffPlateauStopsAfterTheLastAllowedDecay) {
  Tube tube = MakeTube({0.0, 0.4, 0.8});
  TrainOptions t = PlateauOptions(18);
  t.plateau_decay = 0.5;
  t.max_rate_decays = 2;
  Result<TrainSummary> r = tube.model.Train(tube.poses, t, {}, "", nullptr, [] { return false; });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->early_stopped);
  EXPECT_EQ(r->epochs_run, 16);
  EXPECT_EQ(r->rate_decays, 2);
  EXPECT_EQ(r->last.learning_rate, 0.25e-12);
}

// Shapes `lead` (tube bends) then 40 milder bends (0 … 0.78); a fresh small model trained on
// them 15 epochs in batches of 8 on one thread under t's other options, with callbacks that
// hold every plateau off naming anchor 0 behind when `held_off`. Returns shape 0's
// reconstruction error.
double FirstShapeErrorAfter15Epochs(std::vector<double> lead, TrainOptions t, bool held_off) {
  for (int i = 0; i < 40; ++i) lead.push_back(0.02 * i);
  Tube tube = MakeTube(lead);
  ShapeVae m = Make(tube.poses, tube.F, Small());
  t.epochs = 15;
  t.batch_size = 8;
  t.threads = 1;
  Result<TrainSummary> r = held_off ? m.Train(
                                          tube.poses, t, {}, "", nullptr, [] { return false; },
                                          [] { return std::vector<int64_t>{0}; })
                                    : m.Train(tube.poses, t);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (r.ok()) {
    EXPECT_EQ(r->epochs_run, 15);
  }
  return Reconstruction(m, {tube.poses[0]});
}

// Each held-off plateau (epochs 6, 11, 16) doubles the copies of the anchors the callback names
// (out-of-range names ignored), up to batch_size copies; a decay of 1 leaves the rate alone.
TEST(Trainer, HeldOffPlateauBoostsTheAnchorsBehindUpToTheBatchSize) {
  Tube tube = MakeTube({0.0, 0.4, 0.8, 1.2});
  TrainOptions t = PlateauOptions(18);
  t.batch_size = 4;
  t.anchors = 2;
  t.anchor_boost = 2;
  int asked = 0;
  Result<TrainSummary> r = tube.model.Train(
      tube.poses, t, {}, "", nullptr, [] { return false; },
      [&]() -> std::vector<int64_t> {
        ++asked;
        return {1, 2, -1};
      });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->epochs_run, 18);
  EXPECT_EQ(asked, 3);
  EXPECT_EQ(r->rate_decays, 3);
  EXPECT_EQ(r->last.learning_rate, 1e-12);
  EXPECT_EQ(r->anchor_weights, (std::vector<int64_t>{1, 4}));  // 2, 4, then capped at 4
  // Off (the default): no copies, no adaptation, the callback not asked.
  t.anchor_boost = 1;
  asked = 0;
  Tube again = MakeTube({0.0, 0.4, 0.8, 1.2});
  r = again.model.Train(
      again.poses, t, {}, "", nullptr, [] { return false; },
      [&]() -> std::vector<int64_t> {
        ++asked;
        return {1};
      });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(asked, 0);
  EXPECT_EQ(r->rate_decays, 0);
  EXPECT_EQ(r->anchor_weights, (std::vector<int64_t>{1, 1}));
}

// Boosting an anchor the callback names behind makes it reconstruct better after the same
// epochs: the same set, options and seed with anchor_boost 4 and 1. Every window of 2 epochs is
// a plateau (min_improvement 0.9), so the boost applies from epoch 3 on.
TEST(Trainer, BoostedAnchorReconstructsBetter) {
  double error[2] = {0, 0};
  for (int boosted : {0, 1}) {
    TrainOptions t;
    t.patience = 2;
    t.min_improvement = 0.9;
    t.anchors = 2;
    t.anchor_boost = boosted ? 4 : 1;
    error[boosted] = FirstShapeErrorAfter15Epochs({1.4, 1.0}, t, true);
  }
  std::printf("landmark 0 reconstruction: %.4g unboosted, %.4g boosted\n", error[0], error[1]);
  EXPECT_LT(error[1], 0.9 * error[0]);
}

TEST(Trainer, StepsPerEpochCountsAnchoredBatches) {
  TrainOptions t;
  t.batch_size = 16;
  EXPECT_EQ(StepsPerEpoch(300, t), 19);  // ⌈300/16⌉
  t.anchors = 5;                         // 5 anchors + 11 others per batch
  EXPECT_EQ(StepsPerEpoch(300, t), 27);  // ⌈295/11⌉
  t.anchors = 12;                        // at most half a batch: 8 + 8
  EXPECT_EQ(StepsPerEpoch(300, t), 36);  // ⌈288/8⌉
  t.anchors = 300;                       // not fewer than the set: plain shuffling
  EXPECT_EQ(StepsPerEpoch(300, t), 19);
}

// An augmented-set-like training set: one landmark (a strongly bent tube) and 40 shapes spread
// over milder bends. Anchored, the landmark is in every batch and is reconstructed better after
// the same number of steps.
TEST(Trainer, AnchoredShapesAreInEveryBatchAndReconstructBetter) {
  double error[2] = {0, 0};
  for (int anchors : {0, 1}) {
    TrainOptions t;
    t.patience = 0;
    t.anchors = anchors;
    error[anchors] = FirstShapeErrorAfter15Epochs({1.4}, t, false);
  }
  EXPECT_LT(error[1], 0.9 * error[0]);  // measured 0.0077 vs 0.0097
}

TEST(Trainer, CallbackStopsAndTheCheckpointHoldsTheLastEpoch) {
  Tube tube = MakeTube({0.0, 0.4, 0.8});
  const std::vector<MatrixX3d>& poses = tube.poses;
  ShapeVae& m = tube.model;
  TrainOptions t;
  t.epochs = 50;
  const std::string path = test::TempDir() + "/m.pt";
  std::vector<double> eta;
  Result<TrainSummary> r = m.Train(
      poses, t,
      [&](const EpochReport& e) {
        eta.push_back(e.eta_seconds);
        EXPECT_TRUE(std::isfinite(e.reconstruction) && e.reconstruction > 0);
        return e.epoch < 3;
      },
      path);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->interrupted);
  EXPECT_EQ(r->epochs_run, 3);
  EXPECT_EQ(eta.size(), 3u);
  EXPECT_GT(eta[0], 0);
  EXPECT_EQ(ShapeVae::Load(path)->epochs_trained(), 3);
  // Warm start: training again continues the count.
  t.epochs = 2;
  ASSERT_TRUE(m.Train(poses, t, {}, path).ok());
  EXPECT_EQ(ShapeVae::Load(path)->epochs_trained(), 5);
}

TEST(Trainer, RaisedStopFlagEndsBeforeTheFirstStep) {
  Tube tube = MakeTube({0.0, 0.4});
  const std::vector<MatrixX3d>& poses = tube.poses;
  ShapeVae& m = tube.model;
  const Eigen::MatrixXd Z = m.SampleCodes(1, 3);
  const MatrixX3d before = m.Decode(Z)[0];
  std::atomic<bool> stop{true};
  TrainOptions t;
  Result<TrainSummary> r = m.Train(poses, t, {}, "", &stop);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->interrupted);
  EXPECT_EQ(r->epochs_run, 0);
  EXPECT_EQ(m.Decode(Z)[0], before);
}

TEST(Trainer, EnergyEveryEvaluatesArapRegOnEveryNthStep) {
  MatrixX3i F;
  const std::vector<MatrixX3d> poses = test::BentTubePoses({0.0, 0.4, 0.8}, 12, 10, &F);
  VaeOptions v = Small();
  v.num_vertices = poses[0].rows();
  torch::manual_seed(1);
  Vae vae(v);
  TrainOptions t;
  t.energy_every = 2;
  VaeStepper stepper(vae, F, t, WeightType::kCotangentClamped);
  torch::Tensor x = torch::empty({3, v.num_vertices, 3}, torch::kDouble);
  for (int p = 0; p < 3; ++p)
    std::memcpy(x[p].data_ptr<double>(), poses[p].data(), sizeof(double) * poses[p].size());
  x = (0.2 * x).to(torch::kFloat);
  std::mt19937 rng(1);
  for (int step = 0; step < 4; ++step) {
    const StepLosses l = stepper.Step(x, &rng);
    if (step % 2 == 0) {
      EXPECT_GT(l.energy, 0) << "step " << step;
    } else {
      EXPECT_EQ(l.energy, 0) << "step " << step;
    }
  }
}

// LibTorch's matrix products resolve to OpenBLAS, not to the ATLAS that Debian's Ceres names in
// its link interface (README, "VAE training": ATLAS served them and was 2-3x slower).
TEST(Trainer, TorchGemmsRunOnOpenBlas) {
  void* sgemm = dlsym(RTLD_DEFAULT, "sgemm_");
  ASSERT_NE(sgemm, nullptr);
  Dl_info info;
  ASSERT_NE(dladdr(sgemm, &info), 0);
  EXPECT_NE(std::string(info.dli_fname).find("openblas"), std::string::npos) << info.dli_fname;
}

TEST(TrainerBadInput, EachBadOptionIsNamed) {
  const std::vector<std::pair<std::function<void(TrainOptions*)>, std::string>> cases = {
      {[](TrainOptions* t) { t->epochs = 0; }, "train.epochs"},
      {[](TrainOptions* t) { t->batch_size = 0; }, "train.batch_size"},
      {[](TrainOptions* t) { t->learning_rate = -1; }, "train.learning_rate"},
      {[](TrainOptions* t) { t->sigma = -1; }, "train.sigma"},
      {[](TrainOptions* t) { t->limp_weight = -1; }, "train.limp_weight"},
      {[](TrainOptions* t) { t->energy_exponent = 0; }, "train.energy_exponent"},
      {[](TrainOptions* t) { t->energy_samples = -2; }, "train.energy_samples"},
      {[](TrainOptions* t) { t->energy_every = 0; }, "train.energy_every"},
      {[](TrainOptions* t) { t->energy_probes = -1; }, "train.energy_probes"},
      {[](TrainOptions* t) { t->energy_penalty = EnergyPenalty::kPower; }, "train.energy_probes"},
      {[](TrainOptions* t) { t->min_improvement = 1; }, "train.min_improvement"},
      {[](TrainOptions* t) { t->plateau_decay = 0; }, "train.plateau_decay"},
      {[](TrainOptions* t) { t->plateau_decay = 1.5; }, "train.plateau_decay"},
      {[](TrainOptions* t) { t->max_rate_decays = -1; }, "train.max_rate_decays"},
      {[](TrainOptions* t) { t->anchor_boost = 0; }, "train.anchor_boost"},
      {[](TrainOptions* t) { t->anchor_boost = 17; }, "train.anchor_boost"},
      {[](TrainOptions* t) { t->checkpoint_every = 0; }, "train.checkpoint_every"},
      {[](TrainOptions* t) { t->threads = -1; }, "train.threads = -1: must be in [0, 1024]"},
      {[](TrainOptions* t) { t->threads = 100000; },
       "train.threads = 100000: must be in [0, 1024]"},
      {[](TrainOptions* t) { t->device = "tpu"; }, "tpu"},
  };
  for (const auto& [mutate, name] : cases) {
    TrainOptions t;
    mutate(&t);
    const Status s = t.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << name;
    EXPECT_NE(s.message().find(name), std::string::npos) << s.message();
  }
}

TEST(TrainerBadInput, CudaWithoutCudaIsAClearError) {
  if (torch::cuda::is_available()) GTEST_SKIP() << "this LibTorch has CUDA";
  Result<torch::Device> d = ParseDevice("cuda");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("no CUDA"), std::string::npos);
}

TEST(TrainerBadInput, VertexCountDiffers) {
  Tube tube = MakeTube({0.0, 0.4});
  const std::vector<MatrixX3d>& poses = tube.poses;
  ShapeVae& m = tube.model;
  std::vector<MatrixX3d> bad = poses;
  bad[1] = bad[1].topRows(100).eval();
  const Result<TrainSummary> r = m.Train(bad, TrainOptions{});
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("pose 1 has 100 vertices"), std::string::npos);
}

}  // namespace
}  // namespace glass
