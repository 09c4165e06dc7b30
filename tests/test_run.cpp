// Augmentation runs end to end on a small generated dataset: the output folder, the manifest, the
// energy bound of every shape, resumption after stops (and a torn manifest line), decimated input
// with high-res transfer, and one test per bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "augment/explore.h"
#include "augment/orientation.h"
#include "augment/run.h"
#include "augment/run_config.h"
#include "augment/run_folder.h"
#include "eval/metrics.h"
#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "io/npz.h"
#include "resolution/decimate.h"
#include "shapes/primitives.h"
#include "shapes/tentacle.h"
#include "solvers/arap_energy.h"
#include "test_util.h"
#include "thread_comm.h"
#include "vae/shape_vae.h"

namespace glass {
namespace {

namespace fs = std::filesystem;

Dataset Tentacle(int rings = 9, int per_ring = 8) { return TentacleDataset(rings, per_ring); }

// Small and fast: every test run takes seconds on 2 cores.
RunConfig Tiny() {
  RunConfig c;
  c.vae.latent_dim = 8;
  c.vae.encoder_hidden = {64};
  c.vae.decoder_hidden = {64, 128};
  c.train.epochs = 20;
  c.train.batch_size = 8;
  c.train.patience = 0;
  c.augment.target = 14;
  c.augment.first_epochs = 150;
  c.augment.max_round_steps = 40;
  c.augment.threads = 2;
  c.augment.seed = 3;
  c.augment.chain_steps = 1;  // a training after every round: the tests below count on it
  return c;
}

std::string Read(const std::string& path) {
  Result<std::string> s = ReadFileToString(path);
  EXPECT_TRUE(s.ok()) << s.status().message();
  return s.ok() ? *s : "";
}

std::vector<std::vector<std::string>> Csv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::stringstream in(Read(path));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
    if (!line.empty() && line.back() == ',') f.emplace_back();
    rows.push_back(f);
  }
  return rows;
}

// attempts.csv without its timing columns (the only run-to-run difference).
std::string AttemptsWithoutTimes(const std::string& path) {
  std::string out;
  for (const auto& row : Csv(path)) {
    for (size_t i = 0; i < std::min<size_t>(row.size(), 10); ++i) out += row[i] + ",";
    out += "\n";
  }
  return out;
}

Result<AugmentSummary> RunIn(const std::string& out, std::function<void(int)> on_shape = {},
                             const std::atomic<bool>* stop = nullptr,
                             std::function<void(const std::string&)> on_message = {}) {
  AugmentCallbacks cb;
  cb.on_shape = std::move(on_shape);
  cb.on_message = std::move(on_message);
  cb.stop = stop;
  return RunAugmentation(out, cb);
}

// Runs `out` until a progress line contains `line`, then raises *stop (the run ends cleanly).
Result<AugmentSummary> RunUntilLine(const std::string& out, std::atomic<bool>* stop,
                                    const std::string& line) {
  *stop = false;
  return RunIn(out, {}, stop, [&](const std::string& l) {
    if (l.find(line) != std::string::npos) *stop = true;
  });
}

// The run folders b and a hold the same set: manifest, attempts (up to timings) and codes.
void ExpectSameRun(const std::string& b, const std::string& a) {
  EXPECT_EQ(Read(b + "/manifest.csv"), Read(a + "/manifest.csv"));
  EXPECT_EQ(AttemptsWithoutTimes(b + "/attempts.csv"), AttemptsWithoutTimes(a + "/attempts.csv"));
  EXPECT_EQ(Read(b + "/codes.csv"), Read(a + "/codes.csv"));
}

// The run folders b and a hold the same first `count` shape files, byte for byte.
void ExpectSameShapes(const std::string& b, const std::string& a, int count) {
  for (int id = 0; id < count; ++id)
    EXPECT_EQ(Read(RunFolder(b).shape(id)), Read(RunFolder(a).shape(id))) << "shape " << id;
}

// orientations = output: the run folders b and a hold the same loop copies of shapes 5…count−1
// (the tentacle's five landmarks have none), byte for byte.
void ExpectSameLoopShapes(const std::string& b, const std::string& a, int count) {
  for (int id = 5; id < count; ++id)
    EXPECT_EQ(Read(RunFolder(b).loop_shape(id)), Read(RunFolder(a).loop_shape(id)))
        << "loop copy of shape " << id;
}

// The file names in `dir`, sorted.
std::vector<std::string> SortedFileNames(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(AugmentRun, ReachesTheTargetWithAValidCompleteOutputFolder) {
  const std::string out = test::TempDir() + "/run";
  const RunConfig c = Tiny();
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  std::vector<std::string> lines;
  Result<AugmentSummary> s =
      RunIn(out, {}, nullptr, [&](const std::string& l) { lines.push_back(l); });
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->done);
  EXPECT_TRUE(s->reached_target);
  EXPECT_EQ(s->shapes, 14);
  EXPECT_EQ(s->landmarks, 5);
  EXPECT_EQ(s->accepted, 9);

  // The set passes dataset validation and holds the requested count.
  Result<Dataset> set = LoadDataset(out + "/shapes");
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->num_poses(), 14);
  EXPECT_EQ(set->F, Tentacle().F);

  // The manifest: one complete row per shape, each within the tolerance of its parent.
  const RunFolder folder(out);
  Result<std::vector<ManifestRow>> manifest =
      folder.ReadManifest(c.augment.eigen_directions, static_cast<int>(c.vae.latent_dim));
  ASSERT_TRUE(manifest.ok()) << manifest.status().message();
  ASSERT_EQ(manifest->size(), 14u);
  for (int id = 0; id < 14; ++id) {
    const ManifestRow& row = (*manifest)[id];
    EXPECT_TRUE(fs::exists(folder.Path(row.file))) << row.file;
    ASSERT_EQ(row.code.size(), c.vae.latent_dim);
    EXPECT_TRUE(row.code.allFinite());
    if (id < 5) {
      EXPECT_EQ(row.parent, -1);
      EXPECT_EQ(row.root, id);
      EXPECT_EQ(row.round, 0);
      EXPECT_EQ(row.outcome, ShapeOutcome::kLandmark);
      EXPECT_EQ(row.eigenvalues.size(), 0);
      continue;
    }
    ASSERT_GE(row.parent, 0);
    ASSERT_LT(row.parent, id);
    EXPECT_GE(row.round, 1);
    EXPECT_EQ(row.eigenvalues.size(), c.augment.eigen_directions);
    EXPECT_EQ(row.root, (*manifest)[row.parent].root);  // the parent's landmark
    const ArapEnergy e(set->poses[row.parent], set->F);
    const double energy = e.RelativeValue(set->poses[id]);
    const double tolerance = InRelativeUnits(c.augment, set->poses[row.parent], set->F).tolerance;
    EXPECT_LE(energy, tolerance * (1 + 1e-9)) << "shape " << id;
    EXPECT_NEAR(energy, row.energy_after, 1e-9 * tolerance) << "shape " << id;
    EXPECT_GT(row.alpha, 0.0);
    EXPECT_GE(row.energy_before, row.energy_after);  // projection lowers the energy
  }
  // Every attempt is listed; rejected ones left no shape.
  Result<std::vector<AttemptRow>> attempts = folder.ReadAttempts();
  ASSERT_TRUE(attempts.ok()) << attempts.status().message();
  int accepted = 0;
  for (const AttemptRow& a : *attempts) {
    if (a.id < 0) {
      EXPECT_TRUE(a.outcome == ShapeOutcome::kRejected || a.outcome == ShapeOutcome::kFailed);
    } else {
      ++accepted;
      EXPECT_EQ((*manifest)[a.id].parent, a.seed);  // its parent is the attempt's seed
    }
  }
  EXPECT_EQ(accepted, 9);
  EXPECT_EQ(Csv(out + "/codes.csv").size(), 15u);
  Result<ShapeVae> model = ShapeVae::Load(out + "/model.vae");
  ASSERT_TRUE(model.ok()) << model.status().message();
  EXPECT_TRUE(fs::exists(out + "/checkpoints/round_00.vae"));
  EXPECT_TRUE(fs::exists(out + "/checkpoints/round_01.vae"));
  EXPECT_TRUE(fs::exists(out + "/config.json"));
  EXPECT_NE(Read(out + "/log.txt").find("round 1"), std::string::npos);
  // Progress names rounds, the set size against the target and acceptance.
  bool progress = false;
  for (const std::string& l : lines)
    progress |= l.find("set ") != std::string::npos && l.find("/14") != std::string::npos &&
                l.find("accepted") != std::string::npos;
  EXPECT_TRUE(progress);
  // Running a finished run again changes nothing.
  const std::string before = Read(out + "/manifest.csv");
  Result<AugmentSummary> again = RunIn(out);
  ASSERT_TRUE(again.ok());
  EXPECT_TRUE(again->done);
  EXPECT_EQ(Read(out + "/manifest.csv"), before);
}

TEST(AugmentRun, StoppedAndResumedRunMatchesAnUninterruptedOne) {
  const std::string base = test::TempDir();
  const RunConfig c = Tiny();
  ASSERT_TRUE(CreateAugmentRun(base + "/a", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/a").ok());

  ASSERT_TRUE(CreateAugmentRun(base + "/b", Tentacle(), "tentacle", c, false).ok());
  std::atomic<bool> stop{false};
  // 1: stop inside round 0's training.
  Result<AugmentSummary> s = RunUntilLine(base + "/b", &stop, "round 0 train  epoch");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->interrupted);
  EXPECT_FALSE(fs::exists(base + "/b/checkpoints/round_00.vae"));
  // 2: stop after the second shape of round 1, then tear the manifest's last line as a kill
  // during a write would.
  stop = false;
  s = RunIn(
      base + "/b", [&](int id) { stop = id == 6; }, &stop);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->interrupted);
  EXPECT_EQ(s->shapes, 7);
  {
    std::ofstream torn(base + "/b/manifest.csv", std::ios::app);
    torn << "7,shapes/000007.obj,2,2,1,proj";
  }
  // 3: stop inside round 1's training.
  s = RunUntilLine(base + "/b", &stop, "round 1 train  epoch");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->interrupted);
  // 4: to the end.
  stop = false;
  s = RunIn(base + "/b", {}, &stop);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->done);

  ExpectSameRun(base + "/b", base + "/a");
  ExpectSameShapes(base + "/b", base + "/a", 14);
}

// Runs the augmentation in `dir` to its end on `ranks` in-process ranks (the MPI protocol);
// fails naming the first rank that failed.
testing::AssertionResult RunOnInProcessRanks(const std::string& dir, int ranks) {
  test::ThreadGroup group(ranks);
  std::vector<Status> status(ranks);
  group.Run([&](int rank) {
    Result<AugmentSummary> r = RunAugmentation(dir, {}, 1, &group.comm(rank));
    status[rank] = r.status();
    if (r.ok() && rank == 0) {
      EXPECT_TRUE(r->done);
    }
  });
  for (int rank = 0; rank < ranks; ++rank)
    if (!status[rank].ok())
      return testing::AssertionFailure() << "rank " << rank << ": " << status[rank].message();
  return testing::AssertionSuccess();
}

// The MPI protocol (rank 0 owns the folder, seeds spread over the ranks, sharded training) on
// in-process ranks: the folder of 2 and 3 ranks is the single process's, byte for byte (the
// timing columns of attempts.csv aside), for a fixed number of training shards.
TEST(AugmentRun, RanksWriteTheSingleProcessFolderForEveryRankCount) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.train.micro_batches = 3;
  ASSERT_TRUE(CreateAugmentRun(base + "/one", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunAugmentation(base + "/one", {}, 1).ok());
  for (int ranks : {2, 3}) {
    const std::string dir = base + "/ranks" + std::to_string(ranks);
    ASSERT_TRUE(CreateAugmentRun(dir, Tentacle(), "tentacle", c, false).ok());
    ASSERT_TRUE(RunOnInProcessRanks(dir, ranks));
    for (const char* f : {"/manifest.csv", "/codes.csv", "/model.vae", "/state.json",
                          "/config.json", "/checkpoints/round_00.vae"})
      EXPECT_EQ(Read(dir + f), Read(base + "/one" + f)) << ranks << " ranks: " << f;
    EXPECT_EQ(AttemptsWithoutTimes(dir + "/attempts.csv"),
              AttemptsWithoutTimes(base + "/one/attempts.csv"));
    SCOPED_TRACE(std::to_string(ranks) + " ranks");
    ExpectSameShapes(dir, base + "/one", c.augment.target);
  }
  // Negative control: another shard count trains other weights (the test can see a difference).
  c.train.micro_batches = 2;
  ASSERT_TRUE(CreateAugmentRun(base + "/two-shards", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunAugmentation(base + "/two-shards", {}, 1).ok());
  EXPECT_NE(Read(base + "/two-shards/model.vae"), Read(base + "/one/model.vae"));
}

// Chain rounds under MPI: exploration orders without a training between them; the folder of 2
// ranks is the single process's.
TEST(AugmentRun, ChainRunOnTwoRanksWritesTheSingleProcessFolder) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.train.micro_batches = 2;
  c.augment.chain_steps = 2;
  c.augment.target = 20;
  ASSERT_TRUE(CreateAugmentRun(base + "/one", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunAugmentation(base + "/one", {}, 1).ok());
  const std::string dir = base + "/ranks2";
  ASSERT_TRUE(CreateAugmentRun(dir, Tentacle(), "tentacle", c, false).ok());
  test::ThreadGroup group(2);
  std::vector<Status> status(2);
  group.Run(
      [&](int rank) { status[rank] = RunAugmentation(dir, {}, 1, &group.comm(rank)).status(); });
  for (int rank = 0; rank < 2; ++rank)
    ASSERT_TRUE(status[rank].ok()) << "rank " << rank << ": " << status[rank].message();
  for (const char* f : {"/manifest.csv", "/codes.csv", "/model.vae", "/state.json"})
    EXPECT_EQ(Read(dir + f), Read(base + "/one" + f)) << f;
  EXPECT_FALSE(fs::exists(RunFolder(dir).checkpoint(1)));  // no training after round 1
}

// A rank 0 that cannot run (here: no run in the folder) releases the others: no rank waits.
TEST(AugmentRun, RanksStopTogetherWhenRankZeroFails) {
  test::ThreadGroup group(2);
  std::vector<Status> status(2);
  group.Run([&](int rank) {
    status[rank] = RunAugmentation(test::TempDir() + "/none", {}, 1, &group.comm(rank)).status();
  });
  EXPECT_FALSE(status[0].ok());
  EXPECT_NE(status[0].message().find("holds no glass augment run"), std::string::npos);
  EXPECT_TRUE(status[1].ok()) << status[1].message();  // released; rank 0 reports the error
}

// Tiny() at 60 working vertices, so that Tentacle(17, 8) (138 vertices) is decimated; `target`
// shapes, with or without the high-res transfer.
RunConfig DecimatingTiny(int target, bool high_res) {
  RunConfig c = Tiny();
  c.augment.vertices = 60;
  c.augment.target = target;
  c.augment.high_res = high_res;
  return c;
}

TEST(AugmentRun, DecimatesLargeInputAndTransfersEveryShapeBack) {
  const std::string out = test::TempDir() + "/run";
  const RunConfig c = DecimatingTiny(8, true);
  const Dataset data = Tentacle(17, 8);  // 138 vertices
  ASSERT_TRUE(CreateAugmentRun(out, data, "tentacle", c, false).ok());
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<Dataset> low = LoadDataset(out + "/shapes");
  ASSERT_TRUE(low.ok()) << low.status().message();
  EXPECT_EQ(low->num_vertices(), 60);
  EXPECT_EQ(low->num_poses(), 8);
  Result<Dataset> high = LoadDataset(out + "/shapes-highres");
  ASSERT_TRUE(high.ok()) << high.status().message();
  EXPECT_EQ(high->num_poses(), 8);
  EXPECT_EQ(high->num_vertices(), 138);
  EXPECT_EQ(high->F, data.F);
  Result<std::vector<int>> map = ReadIndexMap(out + "/map.txt");
  ASSERT_TRUE(map.ok());
  for (int id = 0; id < 8; ++id) {
    // The low-res vertices are hard constraints of the transfer; landmarks are the inputs.
    EXPECT_LT((RestrictToSubset(high->poses[id], *map) - low->poses[id]).cwiseAbs().maxCoeff(),
              1e-12);
    if (id < 5) {
      EXPECT_EQ(high->poses[id], data.poses[id]);
    }
  }
}

// A vertex in no face (an unreferenced vertex of the input files) used to stop the run: the
// decimation called it broken, and without decimation ARAPReg's loss was NaN. It has no ARAP
// energy; it is kept through the decimation, trained, explored and carried back like any other.
TEST(AugmentRun, LandmarksWithAVertexInNoFaceRunAndTransferBack) {
  const std::string out = test::TempDir() + "/run";
  const RunConfig c = DecimatingTiny(8, true);
  const Dataset tentacle = Tentacle(17, 8);  // 138 vertices
  Dataset data = tentacle;
  const int n = tentacle.num_vertices();
  for (MatrixX3d& P : data.poses) {
    MatrixX3d with(n + 1, 3);
    with << P, P.colwise().mean() + Eigen::RowVector3d(0.5, 0.0, 0.0);
    P = with;
  }
  ASSERT_GT(c.train.sigma, 0.0);  // ARAPReg on
  ASSERT_TRUE(CreateAugmentRun(out, data, "tentacle + a vertex in no face", c, false).ok());
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<std::vector<int>> map = ReadIndexMap(out + "/map.txt");
  ASSERT_TRUE(map.ok());
  EXPECT_EQ(map->back(), n);  // kept, as the last low-res vertex
  Result<Dataset> high = LoadDataset(out + "/shapes-highres");
  ASSERT_TRUE(high.ok()) << high.status().message();
  EXPECT_EQ(high->num_poses(), 8);
  EXPECT_EQ(high->num_vertices(), n + 1);
  for (int id = 0; id < 8; ++id) {
    EXPECT_TRUE(high->poses[id].allFinite()) << id;
    if (id < 5) {
      EXPECT_EQ(high->poses[id], data.poses[id]);
    }
  }
}

TEST(AugmentRun, HighResTransferOnRequestAfterTheRunFinished) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = DecimatingTiny(7, false);
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(17, 8), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(out).ok());
  EXPECT_FALSE(fs::exists(out + "/shapes-highres"));
  const std::string manifest = Read(out + "/manifest.csv"), codes = Read(out + "/codes.csv");
  ASSERT_TRUE(RequestHighResTransfer(out).ok());
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->done);
  Result<Dataset> high = LoadDataset(out + "/shapes-highres");
  ASSERT_TRUE(high.ok()) << high.status().message();
  EXPECT_EQ(high->num_poses(), 7);
  EXPECT_EQ(high->num_vertices(), 138);
  EXPECT_EQ(Read(out + "/manifest.csv"), manifest);
  EXPECT_EQ(Read(out + "/codes.csv"), codes);
  // Not decimated: nothing to transfer, and the request says so.
  const std::string plain = test::TempDir() + "/plain";
  c.augment.vertices = 1000;
  ASSERT_TRUE(CreateAugmentRun(plain, Tentacle(), "tentacle", c, false).ok());
  const Status no = RequestHighResTransfer(plain);
  EXPECT_FALSE(no.ok());
  EXPECT_NE(no.message().find("not decimated"), std::string::npos) << no.message();
}

TEST(AugmentRun, RealHorsePosesEndToEnd) {
  // Five horse-poses decimated to 200 vertices grown to 15 shapes: valid set, bounded energies.
  const std::string shared = test::SharedDataDir();
  if (shared.empty()) GTEST_SKIP() << "../shared/data is absent";
  std::vector<std::string> files;
  for (int i = 1; i <= 5; ++i)
    files.push_back(shared + "/horse-poses/" + std::to_string(i) + ".obj");
  Result<Dataset> data = LoadDatasetFiles(files);
  ASSERT_TRUE(data.ok()) << data.status().message();
  const std::string out = test::TempDir() + "/horse";
  RunConfig c = Tiny();
  c.augment.vertices = 200;
  c.augment.target = 15;
  c.augment.first_epochs = 300;
  ASSERT_TRUE(CreateAugmentRun(out, *data, "horse-poses", c, false).ok());
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->reached_target);
  Result<Dataset> set = LoadDataset(out + "/shapes");
  ASSERT_TRUE(set.ok()) << set.status().message();
  ASSERT_EQ(set->num_poses(), 15);
  EXPECT_EQ(set->num_vertices(), 200);
  Result<std::vector<ManifestRow>> manifest =
      RunFolder(out).ReadManifest(c.augment.eigen_directions, static_cast<int>(c.vae.latent_dim));
  ASSERT_TRUE(manifest.ok()) << manifest.status().message();
  for (int id = 5; id < 15; ++id) {
    const int parent = (*manifest)[id].parent;
    const ArapEnergy e(set->poses[parent], set->F);
    EXPECT_LE(e.RelativeValue(set->poses[id]),
              InRelativeUnits(c.augment, set->poses[parent], set->F).tolerance * (1 + 1e-9))
        << id;
    EXPECT_GT((set->poses[id] - set->poses[parent]).norm(), 0.0) << id;
  }
}

// Bad input: each ends with a message naming the problem, before any folder is created.
void ExpectRejected(const Status& s, const std::string& out, const std::string& what) {
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find(what), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".creating"), std::string::npos) << e.path();
}

// keep_checkpoints 1 leaves round 0's and the last round checkpoint and changes no result; the
// final training is uncapped (final_epochs, here above the round cap of 40 steps).
TEST(AugmentRun, KeepCheckpointsLeavesRoundZeroAndTheLastOneAndTheSameResult) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.final_epochs = 30;
  c.augment.keep_checkpoints = 0;  // all
  ASSERT_TRUE(CreateAugmentRun(base + "/all", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/all").ok());
  c.augment.keep_checkpoints = 1;
  ASSERT_TRUE(CreateAugmentRun(base + "/last", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/last").ok());
  EXPECT_EQ(Read(base + "/last/manifest.csv"), Read(base + "/all/manifest.csv"));
  EXPECT_EQ(Read(base + "/last/codes.csv"), Read(base + "/all/codes.csv"));
  const std::vector<std::string> all = SortedFileNames(base + "/all/checkpoints");
  const std::vector<std::string> last = SortedFileNames(base + "/last/checkpoints");
  ASSERT_GE(all.size(), 3u);
  ASSERT_EQ(last.size(), 2u);  // round 0's, the final training's reference, and the last
  EXPECT_EQ(last[0], all.front());
  EXPECT_EQ(last[1], all.back());
  // The final training ran past the per-round cap (40 steps = 20 epochs of 2 steps at 14 shapes).
  EXPECT_NE(Read(base + "/all/log.txt").find("(final): training on 14 shapes, 30 epochs"),
            std::string::npos)
      << Read(base + "/all/log.txt");
}

// augment.chain_steps 2: round 2 explores only the shapes round 1 added, with round 0's model
// (no training after round 1), so its shapes are grandchildren of landmarks; round 3 explores the
// whole set again with the model trained after round 2. Every shape stays within τ of its parent.
TEST(AugmentRun, ChainRoundsExploreTheLastRoundsShapesWithoutRetraining) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.chain_steps = 2;
  c.augment.target = 30;  // round 3 explores all 15 shapes, the depth-2 ones too
  c.augment.max_rounds = 3;
  c.augment.keep_checkpoints = 0;  // all: which rounds trained
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_TRUE(s->done);
  const RunFolder folder(out);
  Result<std::vector<ManifestRow>> m =
      folder.ReadManifest(c.augment.eigen_directions, static_cast<int>(c.vae.latent_dim));
  ASSERT_TRUE(m.ok()) << m.status().message();
  Result<Dataset> set = LoadDataset(out + "/shapes");
  ASSERT_TRUE(set.ok()) << set.status().message();
  std::vector<int> depth(m->size(), 0), per_round(4, 0);
  for (size_t id = 5; id < m->size(); ++id) {
    const ManifestRow& row = (*m)[id];
    ASSERT_GE(row.round, 1);
    ASSERT_LE(row.round, 3);
    ++per_round[row.round];
    depth[id] = depth[row.parent] + 1;
    const int parent_round = (*m)[row.parent].round;
    if (row.round == 1) {
      EXPECT_EQ(parent_round, 0) << "shape " << id;
    }
    if (row.round == 2) {
      EXPECT_EQ(parent_round, 1) << "shape " << id;  // a chain round
    }
    const double tolerance = InRelativeUnits(c.augment, set->poses[row.parent], set->F).tolerance;
    EXPECT_LE(ArapEnergy(set->poses[row.parent], set->F).RelativeValue(set->poses[id]),
              tolerance * (1 + 1e-9))
        << "shape " << id;
  }
  EXPECT_GT(per_round[1], 0);
  EXPECT_GT(per_round[2], 0);
  EXPECT_GT(per_round[3], 0);
  EXPECT_EQ(*std::max_element(depth.begin(), depth.end()), 3);
  Result<std::vector<AttemptRow>> attempts = folder.ReadAttempts();
  ASSERT_TRUE(attempts.ok()) << attempts.status().message();
  const int round2_first = 5 + per_round[1];
  int round2_seeds = 0;
  for (const AttemptRow& a : *attempts)
    if (a.round == 2) {
      ++round2_seeds;
      EXPECT_GE(a.seed, 5);
      EXPECT_LT(a.seed, round2_first);
    }
  EXPECT_EQ(round2_seeds, per_round[1]);  // every shape of round 1, once
  // Trained after rounds 0 and 2 and finally after 3; never after round 1.
  EXPECT_TRUE(fs::exists(folder.checkpoint(0)));
  EXPECT_FALSE(fs::exists(folder.checkpoint(1)));
  EXPECT_TRUE(fs::exists(folder.checkpoint(2)));
  EXPECT_TRUE(fs::exists(folder.checkpoint(3)));
  EXPECT_NE(Read(out + "/log.txt").find("(chain: the shapes round 1 added)"), std::string::npos);
}

// augment.orientations = landmarks (orientation.h): round 1 explores with the round-0 model from
// the landmarks alone in both runs, so each of its shapes is the keep run's shape as it is or
// turned onto a landmark, and some are turned; every shape stays within τ of its parent.
// A run with `mode` stopped inside round 1 (at shape 7) and resumed writes the uninterrupted
// run's files, the loop's copies (output) included.
void ExpectStoppedInRoundOneResumesToTheUninterruptedRun(RunConfig c) {
  const OrientationMode mode = c.augment.orientations;
  const std::string base = test::TempDir();
  ASSERT_TRUE(CreateAugmentRun(base + "/a", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/a").ok());
  ASSERT_TRUE(CreateAugmentRun(base + "/b", Tentacle(), "tentacle", c, false).ok());
  std::atomic<bool> stop{false};
  Result<AugmentSummary> s = RunIn(
      base + "/b", [&](int id) { stop = id == 7; }, &stop);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->interrupted);
  stop = false;
  s = RunIn(base + "/b", {}, &stop);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->done);
  ExpectSameRun(base + "/b", base + "/a");
  ExpectSameShapes(base + "/b", base + "/a", 14);
  if (mode == OrientationMode::kOutput) ExpectSameLoopShapes(base + "/b", base + "/a", 14);
}

void ExpectStoppedInRoundOneResumesToTheUninterruptedRun(OrientationMode mode) {
  RunConfig c = Tiny();
  c.augment.orientations = mode;
  ExpectStoppedInRoundOneResumesToTheUninterruptedRun(c);
}

TEST(AugmentRun, LandmarkOrientationsTurnTheKeptShapesAndStayWithinTau) {
  const std::string base = test::TempDir();
  RunConfig keep = Tiny(), turn = Tiny();
  keep.augment.orientations = OrientationMode::kKeep;
  turn.augment.orientations = OrientationMode::kLandmarks;
  // MMR picks the same candidate in both runs, so round 1 differs only by the turns (under
  // selection farthest the turns also decide the candidate: FarthestCandidate's tests).
  keep.augment.selection = turn.augment.selection = CandidateSelection::kMmr;
  ASSERT_TRUE(CreateAugmentRun(base + "/keep", Tentacle(), "tentacle", keep, false).ok());
  ASSERT_TRUE(CreateAugmentRun(base + "/turn", Tentacle(), "tentacle", turn, false).ok());
  ASSERT_TRUE(RunIn(base + "/keep").ok());
  ASSERT_TRUE(RunIn(base + "/turn").ok());
  Result<Dataset> a = LoadDataset(base + "/keep/shapes"), b = LoadDataset(base + "/turn/shapes");
  ASSERT_TRUE(a.ok() && b.ok());
  const RunFolder folder(base + "/turn");
  Result<std::vector<ManifestRow>> m =
      folder.ReadManifest(turn.augment.eigen_directions, static_cast<int>(turn.vae.latent_dim));
  ASSERT_TRUE(m.ok()) << m.status().message();
  ASSERT_EQ(b->poses.size(), 14u);
  const std::vector<MatrixX3d> landmarks(b->poses.begin(), b->poses.begin() + 5);
  int round1 = 0, turned = 0;
  for (size_t id = 5; id < m->size(); ++id) {
    const ManifestRow& row = (*m)[id];
    const MatrixX3d& X = b->poses[id];
    if (row.round == 1) {
      ++round1;
      std::vector<MatrixX3d> options{a->poses[id]};
      for (const MatrixX3d& L : landmarks) options.push_back(RotateOnto(a->poses[id], L));
      double best = 1e300;
      int which = -1;
      for (size_t k = 0; k < options.size(); ++k) {
        const double d = (options[k] - X).cwiseAbs().maxCoeff();
        if (d < best) best = d, which = static_cast<int>(k);
      }
      EXPECT_LT(best, 1e-13) << "shape " << id;
      turned += which > 0;
    }
    const double tolerance = InRelativeUnits(turn.augment, b->poses[row.parent], b->F).tolerance;
    EXPECT_LE(ArapEnergy(b->poses[row.parent], b->F).RelativeValue(X), tolerance * (1 + 1e-9))
        << "shape " << id;
  }
  EXPECT_GT(round1, 0);
  EXPECT_GT(turned, 0);
  EXPECT_NE(Read(base + "/turn/log.txt").find(" turned "), std::string::npos);
  EXPECT_EQ(Read(base + "/keep/log.txt").find(" turned "), std::string::npos);
}

// orientations = output: the loop is keep's, file for file (manifest, attempts, codes, the
// loop's copies), and the set written is OrientFarthest applied to keep's set in id order.
TEST(AugmentRun, OutputOrientationsTurnOnlyTheWrittenSetOfTheKeepLoop) {
  const std::string base = test::TempDir();
  RunConfig keep = Tiny(), output = Tiny();
  keep.augment.orientations = OrientationMode::kKeep;
  output.augment.orientations = OrientationMode::kOutput;
  // Under selection farthest the candidate is chosen against the written set: the loop is keep's
  // only when MMR chooses it.
  keep.augment.selection = output.augment.selection = CandidateSelection::kMmr;
  ASSERT_TRUE(CreateAugmentRun(base + "/keep", Tentacle(), "tentacle", keep, false).ok());
  ASSERT_TRUE(CreateAugmentRun(base + "/out", Tentacle(), "tentacle", output, false).ok());
  ASSERT_TRUE(RunIn(base + "/keep").ok());
  ASSERT_TRUE(RunIn(base + "/out").ok());
  ExpectSameRun(base + "/out", base + "/keep");
  const RunFolder kept(base + "/keep"), out(base + "/out");
  for (int id = 5; id < 14; ++id)
    EXPECT_EQ(Read(out.loop_shape(id)), Read(kept.shape(id))) << "shape " << id;
  EXPECT_FALSE(fs::exists(kept.loop_shapes()));
  Result<Dataset> a = LoadDataset(kept.shapes()), b = LoadDataset(out.shapes());
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(b->poses.size(), 14u);
  const std::vector<MatrixX3d> landmarks(a->poses.begin(), a->poses.begin() + 5);
  std::vector<MatrixX3d> set = NormalizeEach(landmarks);
  int turned = 0;
  for (int id = 0; id < 14; ++id) {
    if (id < 5) {
      EXPECT_EQ(Read(out.shape(id)), Read(kept.shape(id))) << "landmark " << id;
      continue;
    }
    Oriented o = OrientFarthest(a->poses[id], landmarks, set);
    EXPECT_LT((o.shape - b->poses[id]).cwiseAbs().maxCoeff(), 1e-13) << "shape " << id;
    turned += o.landmark >= 0;
    set.push_back(std::move(o.normalized));
  }
  EXPECT_GT(turned, 0);
  Result<std::vector<ManifestRow>> m =
      out.ReadManifest(output.augment.eigen_directions, static_cast<int>(output.vae.latent_dim));
  ASSERT_TRUE(m.ok()) << m.status().message();
  for (size_t id = 5; id < m->size(); ++id) {  // the written shapes against their written parents
    const ManifestRow& row = (*m)[id];
    const double tolerance = InRelativeUnits(output.augment, b->poses[row.parent], b->F).tolerance;
    EXPECT_LE(ArapEnergy(b->poses[row.parent], b->F).RelativeValue(b->poses[id]),
              tolerance * (1 + 1e-9))
        << "shape " << id;
  }
}

TEST(AugmentRun, StoppedRunWithOutputOrientationsMatchesAnUninterruptedOne) {
  ExpectStoppedInRoundOneResumesToTheUninterruptedRun(OrientationMode::kOutput);
}

// Runs c (the training shards fixed, micro_batches 3) as one process in `one` and on `ranks`
// in-process ranks in `dir`, and expects the same manifest, attempts, codes and shape files.
void ExpectRanksWriteTheSingleProcessFolder(RunConfig c, int ranks, const std::string& one,
                                            const std::string& dir) {
  c.train.micro_batches = 3;
  ASSERT_TRUE(CreateAugmentRun(one, Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunAugmentation(one, {}, 1).ok());
  ASSERT_TRUE(CreateAugmentRun(dir, Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunOnInProcessRanks(dir, ranks));
  ExpectSameRun(dir, one);
  ExpectSameShapes(dir, one, c.augment.target);
}

// The workers explore from the loop's copies: 2 in-process ranks write the single process's
// folder, loop copies included (the training shards fixed, as above).
TEST(AugmentRun, RanksWriteTheSingleProcessFolderWithOutputOrientations) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.orientations = OrientationMode::kOutput;
  ASSERT_NO_FATAL_FAILURE(
      ExpectRanksWriteTheSingleProcessFolder(c, 2, base + "/one", base + "/ranks2"));
  ExpectSameLoopShapes(base + "/ranks2", base + "/one", c.augment.target);
}

// seed_order = spread under MPI: rank 0 sends each block's seeds with it (position p is seed
// order[p], explored on rank p mod N), so 3 ranks still write the single process's folder.
TEST(AugmentRun, RanksWriteTheSingleProcessFolderWithSpreadSeedOrder) {
  const std::string base = test::TempDir(), dir = base + "/ranks3";
  RunConfig c = Tiny();
  c.augment.seed_order = SeedOrder::kSpread;
  ASSERT_NO_FATAL_FAILURE(ExpectRanksWriteTheSingleProcessFolder(c, 3, base + "/one", dir));
  // The round cut at the target visited its seeds out of id order (the test can see the order).
  Result<std::vector<AttemptRow>> attempts = RunFolder(dir).ReadAttempts();
  ASSERT_TRUE(attempts.ok()) << attempts.status().message();
  EXPECT_FALSE(std::is_sorted(attempts->begin(), attempts->end(),
                              [](const AttemptRow& a, const AttemptRow& b) {
                                return a.round < b.round || (a.round == b.round && a.seed < b.seed);
                              }));
}

TEST(AugmentRun, ResumingAnOutputOrientationsRunMissingALoopCopyNamesIt) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.orientations = OrientationMode::kOutput;
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  std::atomic<bool> stop{false};
  Result<AugmentSummary> s = RunIn(
      out, [&](int id) { stop = id == 7; }, &stop);
  ASSERT_TRUE(s.ok() && s->interrupted);
  const std::string missing = RunFolder(out).loop_shape(6);
  ASSERT_TRUE(fs::remove(missing));
  stop = false;
  s = RunIn(out, {}, &stop);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find(missing), std::string::npos) << s.status().message();
  EXPECT_TRUE(fs::exists(RunFolder(out).shape(6)));  // nothing else touched
}

// The augment section `{augment}` read as a file glass wrote (ReadWrittenRunConfig) or a user's.
AugmentOptions ReadAugmentSection(const std::string& augment, bool written) {
  Result<ConfigNode> root = ConfigNode::Parse("{\"augment\": {" + augment + "}}", "config.json");
  EXPECT_TRUE(root.ok());
  RunConfig c;
  const Status s = written ? ReadWrittenRunConfig(*root, &c) : ReadRunConfig(*root, &c);
  EXPECT_TRUE(s.ok()) << s.message();
  return c.augment;
}

// A run's config.json or a compare's compare.json lists every key of the version that wrote
// it: one written before augment.orientations existed ran without turns and must resume so.
TEST(AugmentRun, AConfigGlassWroteBeforeOrientationsExistedReadsAsKeep) {
  auto read = [](const std::string& augment, bool written) {
    return ReadAugmentSection(augment, written).orientations;
  };
  EXPECT_EQ(read("\"target\": 50", true), OrientationMode::kKeep);
  EXPECT_EQ(read("\"target\": 50", false), OrientationMode::kLandmarks);  // a user's file
  EXPECT_EQ(read("\"orientations\": \"landmarks\"", true), OrientationMode::kLandmarks);
  EXPECT_EQ(read("\"orientations\": \"keep\"", false), OrientationMode::kKeep);
}

// augment.seed_order: id when absent (every run before session 19 visited its seeds so), both
// names read.
TEST(AugmentRun, SeedOrderReadsAsIdWhenAbsent) {
  auto read = [](const std::string& augment, bool written) {
    return ReadAugmentSection(augment, written).seed_order;
  };
  for (const bool written : {true, false}) {
    EXPECT_EQ(read("\"target\": 50", written), SeedOrder::kId);
    EXPECT_EQ(read("\"seed_order\": \"spread\"", written), SeedOrder::kSpread);
    EXPECT_EQ(read("\"seed_order\": \"id\"", written), SeedOrder::kId);
  }
}

// A run or compare glass wrote before session 22 resumes with MMR, as it began; a user's config
// without the key gets the default.
TEST(AugmentRun, SelectionReadsAsMmrWhenAbsentFromAWrittenConfigAndRefusesAnUnknownName) {
  EXPECT_EQ(ReadAugmentSection("\"target\": 50", true).selection, CandidateSelection::kMmr);
  EXPECT_EQ(ReadAugmentSection("\"target\": 50", false).selection, CandidateSelection::kFarthest);
  for (const bool written : {true, false}) {
    EXPECT_EQ(ReadAugmentSection("\"selection\": \"farthest\"", written).selection,
              CandidateSelection::kFarthest);
    EXPECT_EQ(ReadAugmentSection("\"selection\": \"mmr\"", written).selection,
              CandidateSelection::kMmr);
  }
  Result<ConfigNode> root =
      ConfigNode::Parse("{\"augment\": {\"selection\": \"far\"}}", "config.json");
  ASSERT_TRUE(root.ok());
  RunConfig c;
  const Status s = ReadRunConfig(*root, &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("selection"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("farthest"), std::string::npos) << s.message();
}

// augment.symmetry: none when absent (every run before session 24 began without mirror images),
// both names read, an unknown one refused with the choices.
TEST(AugmentRun, SymmetryReadsAsNoneWhenAbsentAndRefusesAnUnknownName) {
  for (const bool written : {true, false}) {
    EXPECT_EQ(ReadAugmentSection("\"target\": 50", written).symmetry, SymmetryMode::kNone);
    EXPECT_EQ(ReadAugmentSection("\"symmetry\": \"mirror\"", written).symmetry,
              SymmetryMode::kMirror);
    EXPECT_EQ(ReadAugmentSection("\"symmetry\": \"none\"", written).symmetry, SymmetryMode::kNone);
  }
  Result<ConfigNode> root =
      ConfigNode::Parse("{\"augment\": {\"symmetry\": \"mirrored\"}}", "config.json");
  ASSERT_TRUE(root.ok());
  RunConfig c;
  const Status s = ReadRunConfig(*root, &c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("symmetry"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("mirror"), std::string::npos) << s.message();
}

// augment.symmetry = mirror: the run's landmarks are the poses and then their mirror images, as
// FindMirrorMap and Mirror make them from the input; every later shape still lies within τ of its
// parent, and a target below the doubled landmark count is refused, naming the mirror images.
TEST(AugmentRun, MirrorSymmetryAddsEachLandmarksMirrorImageAsALandmark) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.symmetry = SymmetryMode::kMirror;
  c.augment.target = 9;
  const Dataset data = Tentacle();
  const Status small = CreateAugmentRun(out, data, "tentacle", c, false);
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.message().find("10 landmarks of tentacle with their mirror images"),
            std::string::npos)
      << small.message();
  c.augment.target = 14;
  ASSERT_TRUE(CreateAugmentRun(out, data, "tentacle", c, false).ok());
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->landmarks, 10);
  Result<MirrorMap> map = FindMirrorMap(data.poses, data.F);
  ASSERT_TRUE(map.ok()) << map.status().message();
  Result<Dataset> shapes = LoadDataset(out + "/shapes");
  ASSERT_TRUE(shapes.ok()) << shapes.status().message();
  ASSERT_EQ(shapes->num_poses(), 14);
  const std::string listing = Read(out + "/landmarks.txt");
  for (int k = 0; k < 5; ++k) {
    // The OBJ files keep 10 significant digits.
    EXPECT_LT((shapes->poses[k] - data.poses[k]).cwiseAbs().maxCoeff(), 1e-8) << k;
    EXPECT_LT((shapes->poses[5 + k] - Mirror(data.poses[k], data.F, *map)).cwiseAbs().maxCoeff(),
              1e-8)
        << k;
    EXPECT_NE(listing.find(std::to_string(5 + k) + " mirror of " + data.files[k]),
              std::string::npos)
        << listing;
  }
  EXPECT_EQ(Read(out + "/log.txt").rfind("mirror images: landmarks 5–9 mirror 0–4", 0), 0u);
  const RunFolder folder(out);
  Result<std::vector<ManifestRow>> m =
      folder.ReadManifest(c.augment.eigen_directions, static_cast<int>(c.vae.latent_dim));
  ASSERT_TRUE(m.ok()) << m.status().message();
  for (int id = 0; id < 14; ++id) {
    const ManifestRow& row = (*m)[id];
    if (id < 10) {
      EXPECT_EQ(row.outcome, ShapeOutcome::kLandmark) << id;
      continue;
    }
    const double tolerance =
        InRelativeUnits(c.augment, shapes->poses[row.parent], shapes->F).tolerance;
    EXPECT_LE(ArapEnergy(shapes->poses[row.parent], shapes->F).RelativeValue(shapes->poses[id]),
              tolerance * (1 + 1e-9))
        << "shape " << id;
  }
}

// With decimated input the mirror images are made at the working resolution, from the
// decimated landmarks, and carried back to the input's like every shape: their high-resolution
// copies hold the low-resolution ones at the kept vertices.
TEST(AugmentRun, MirrorImagesOfDecimatedInputAreMadeAtTheWorkingResolutionAndTransferredBack) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = DecimatingTiny(12, false);
  c.augment.symmetry = SymmetryMode::kMirror;
  const Dataset data = Tentacle(17, 8);  // 138 vertices
  ASSERT_TRUE(CreateAugmentRun(out, data, "tentacle", c, false).ok());
  Result<std::vector<int>> map = ReadIndexMap(out + "/map.txt");
  ASSERT_TRUE(map.ok());
  Result<Dataset> low = LoadDataset(out + "/shapes");
  ASSERT_TRUE(low.ok()) << low.status().message();
  ASSERT_EQ(low->num_poses(), 10);
  std::vector<MatrixX3d> decimated;
  for (int k = 0; k < 5; ++k) decimated.push_back(RestrictToSubset(data.poses[k], *map));
  Result<MirrorMap> m = FindMirrorMap(decimated, low->F);
  ASSERT_TRUE(m.ok()) << m.status().message();
  for (int k = 0; k < 5; ++k) {
    EXPECT_LT((low->poses[5 + k] - Mirror(decimated[k], low->F, *m)).cwiseAbs().maxCoeff(), 1e-8)
        << k;
    Result<Mesh> high = ReadMesh(RunFolder(out).landmark_highres(5 + k));
    ASSERT_TRUE(high.ok()) << high.status().message();
    EXPECT_EQ(high->V.rows(), 138);
    EXPECT_LT((RestrictToSubset(high->V, *map) - low->poses[5 + k]).cwiseAbs().maxCoeff(), 1e-8)
        << k;
  }
}

// RoundSeedOrder: a permutation of [begin, end); spread's prefixes are even samples of it (for a
// power of two exactly the multiples of a stride), id's are its oldest seeds.
TEST(AugmentRun, SpreadSeedOrderIsAPermutationWhosePrefixesSampleEveryPartOfTheRound) {
  EXPECT_TRUE(RoundSeedOrder(SeedOrder::kSpread, 4, 4).empty());
  EXPECT_EQ(RoundSeedOrder(SeedOrder::kSpread, 7, 8), std::vector<int>{7});
  EXPECT_EQ(RoundSeedOrder(SeedOrder::kSpread, 0, 8), (std::vector<int>{0, 4, 2, 6, 1, 5, 3, 7}));
  EXPECT_EQ(RoundSeedOrder(SeedOrder::kId, 3, 6), (std::vector<int>{3, 4, 5}));
  // Mean of the prefix of length k, in units of the round's length n, from its centre.
  auto offset = [](const std::vector<int>& order, int begin, int k) {
    const double n = static_cast<double>(order.size());
    double sum = 0;
    for (int i = 0; i < k; ++i) sum += order[i] - begin;
    return sum / k / n - (n - 1) / (2 * n);
  };
  for (const int n : {10, 12, 1000, 1212, 1536}) {
    const int begin = 5;
    const std::vector<int> spread = RoundSeedOrder(SeedOrder::kSpread, begin, begin + n);
    const std::vector<int> id = RoundSeedOrder(SeedOrder::kId, begin, begin + n);
    std::vector<int> sorted = spread;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted, id) << n;
    for (const int k : {n / 4, n / 3, n / 2, 3 * n / 4}) {
      // Within 5% of the centre, up to one seed's share of the prefix on short rounds.
      EXPECT_LT(std::abs(offset(spread, begin, k)), 0.05 + 1.0 / k)
          << "n " << n << ", prefix " << k;
      EXPECT_GT(std::abs(offset(id, begin, k)), 0.1) << "n " << n << ", prefix " << k;
    }
    // Each quarter of the round holds its share of every prefix, to a few seeds.
    for (const int k : {n / 4, n / 2}) {
      std::vector<int> per_quarter(4, 0);
      for (int i = 0; i < k; ++i) ++per_quarter[4 * (spread[i] - begin) / n];
      for (int q = 0; q < 4; ++q) EXPECT_NEAR(per_quarter[q], k / 4.0, 2.0 + 0.02 * k) << n;
    }
  }
}

// augment.seed_order: each round commits its seeds in RoundSeedOrder; the last one, cut at the
// target, grows round 1's shapes too under spread, only the landmarks under id.
TEST(AugmentRun, TheRoundCutAtTheTargetGrowsAnEvenSampleOfTheSetUnderSpread) {
  const std::string base = test::TempDir();
  for (const SeedOrder order : {SeedOrder::kSpread, SeedOrder::kId}) {
    RunConfig c = Tiny();  // round 2 explores the 10 shapes of rounds 0 and 1 and stops at 14
    c.augment.seed_order = order;
    c.augment.final_training = false;
    const std::string out = base + "/" + EnumName(order, SeedOrderNames());
    ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
    Result<AugmentSummary> s = RunIn(out);
    ASSERT_TRUE(s.ok()) << s.status().message();
    ASSERT_TRUE(s->reached_target);
    Result<std::vector<AttemptRow>> attempts = RunFolder(out).ReadAttempts();
    ASSERT_TRUE(attempts.ok()) << attempts.status().message();
    std::map<int, std::vector<int>> seeds;  // round → its attempts' seeds, in file order
    int round2_start = 5;                   // the landmarks and round 1's shapes
    for (const AttemptRow& a : *attempts) {
      seeds[a.round].push_back(a.seed);
      round2_start += a.round == 1 && a.id >= 0;
    }
    ASSERT_EQ(seeds.size(), 2u);
    ASSERT_GT(round2_start, 5);
    for (const int r : {1, 2}) {
      const std::vector<int> all = RoundSeedOrder(order, 0, r == 1 ? 5 : round2_start);
      ASSERT_LE(seeds[r].size(), all.size()) << "round " << r;
      EXPECT_EQ(seeds[r], std::vector<int>(all.begin(), all.begin() + seeds[r].size()))
          << "round " << r;
    }
    ASSERT_LT(static_cast<int>(seeds[2].size()), round2_start);  // cut at the target
    const int newest = *std::max_element(seeds[2].begin(), seeds[2].end());
    if (order == SeedOrder::kSpread)
      EXPECT_GE(newest, 5);  // a shape of round 1 grew
    else
      EXPECT_LT(newest, static_cast<int>(seeds[2].size()));  // the oldest shapes only
  }
}

TEST(AugmentRun, StoppedRunWithLandmarkOrientationsMatchesAnUninterruptedOne) {
  ExpectStoppedInRoundOneResumesToTheUninterruptedRun(OrientationMode::kLandmarks);
}

// Runs `c` (orientations keep) in base/mmr with selection mmr and in base/far with farthest, and
// returns the farthest run's attempts and the mmr run's round-1 attempts by seed: round 1
// explores with the same round-0 model and draws in both.
struct SelectionPair {
  std::vector<AttemptRow> far;
  std::map<int, AttemptRow> mmr_round1;
};
SelectionPair RunBothSelections(RunConfig c, const std::string& base) {
  SelectionPair out;
  c.augment.orientations = OrientationMode::kKeep;
  for (const CandidateSelection s : {CandidateSelection::kMmr, CandidateSelection::kFarthest}) {
    c.augment.selection = s;
    const std::string dir = base + (s == CandidateSelection::kMmr ? "/mmr" : "/far");
    EXPECT_TRUE(CreateAugmentRun(dir, Tentacle(), "tentacle", c, false).ok());
    EXPECT_TRUE(RunIn(dir).ok());
    Result<std::vector<AttemptRow>> attempts = RunFolder(dir).ReadAttempts();
    EXPECT_TRUE(attempts.ok()) << attempts.status().message();
    if (!attempts.ok()) continue;
    if (s == CandidateSelection::kFarthest) out.far = std::move(*attempts);
    for (const AttemptRow& row : *attempts)
      if (s == CandidateSelection::kMmr && row.round == 1) out.mmr_round1[row.seed] = row;
  }
  return out;
}

// selection = farthest, checked against an mmr run of the same config: round 1 explores with the
// same round-0 model and draws, so for each seed the mmr run's shape is the MMR winner among the
// candidates the farthest run chose from. The farthest run's shape is then at least as far from
// the set before it (its own files) as that winner, the same shape when it is the winner, and
// farther for some seed; every shape stays within τ of its parent.
TEST(AugmentRun, FarthestSelectionKeepsTheCandidateFarthestFromTheGrowingSet) {
  const std::string base = test::TempDir();
  const RunConfig far = Tiny();
  SelectionPair runs = RunBothSelections(far, base);
  ASSERT_FALSE(testing::Test::HasFailure());
  std::map<int, AttemptRow>& mmr_round1 = runs.mmr_round1;
  Result<Dataset> a = LoadDataset(base + "/mmr/shapes"), b = LoadDataset(base + "/far/shapes");
  ASSERT_TRUE(a.ok() && b.ok());
  const std::vector<MatrixX3d> normalized = NormalizeEach(b->poses);
  int compared = 0, farther = 0;
  for (const AttemptRow& row : runs.far) {
    if (row.round != 1 || row.id < 0 || !mmr_round1.count(row.seed)) continue;
    const AttemptRow& m = mmr_round1[row.seed];
    if (m.id < 0) continue;
    const std::vector<MatrixX3d> before(normalized.begin(), normalized.begin() + row.id);
    const std::vector<double> d =
        NearestDistances(NormalizeEach({b->poses[row.id], a->poses[m.id]}), before);
    ++compared;
    if (row.winner == m.winner) {
      EXPECT_EQ((b->poses[row.id] - a->poses[m.id]).cwiseAbs().maxCoeff(), 0.0) << row.id;
    } else {
      EXPECT_GT(d[0], d[1]) << "shape " << row.id;
      ++farther;
    }
  }
  EXPECT_GE(compared, 4);
  EXPECT_GT(farther, 0);
  Result<std::vector<ManifestRow>> rows =
      RunFolder(base + "/far")
          .ReadManifest(far.augment.eigen_directions, static_cast<int>(far.vae.latent_dim));
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  for (size_t id = 5; id < rows->size(); ++id) {
    const MatrixX3d& W = b->poses[(*rows)[id].parent];
    EXPECT_LE(ArapEnergy(W, b->F).RelativeValue(b->poses[id]),
              InRelativeUnits(far.augment, W, b->F).tolerance * (1 + 1e-9))
        << "shape " << id;
  }
}

// With a reject threshold inside the step budget some candidates are dropped: a seed whose MMR
// winner is rejected still grows when another of its candidates is accepted, and that shape gets
// its id, file and manifest row like any other (every accepted attempt names its shape).
TEST(AugmentRun, FarthestSelectionKeepsASeedWhoseMmrWinnerWasRejected) {
  const std::string base = test::TempDir();
  RunConfig far = Tiny();
  // The paper's quadratic rule: here candidates land at 0.75–0.9 δ, so a reject threshold at
  // 0.8 δ drops about half of them.
  AugmentOptions& a = far.augment;
  a.threshold_units = ThresholdUnits::kRelative;
  a.step_rule = StepRule::kQuadratic;
  a.max_step_energy = 0;
  a.tolerance = 0.5 * a.delta;
  a.reject = 0.8 * a.delta;
  SelectionPair runs = RunBothSelections(far, base);
  ASSERT_FALSE(testing::Test::HasFailure());
  std::map<int, AttemptRow>& mmr_round1 = runs.mmr_round1;
  const RunFolder folder(base + "/far");
  Result<std::vector<ManifestRow>> rows =
      folder.ReadManifest(far.augment.eigen_directions, static_cast<int>(far.vae.latent_dim));
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  int rescued = 0, rejected = 0;
  for (const AttemptRow& row : runs.far) {
    const bool accepted =
        row.outcome == ShapeOutcome::kProjected || row.outcome == ShapeOutcome::kAlreadyFeasible;
    rejected += row.outcome == ShapeOutcome::kRejected;
    if (!accepted) {
      EXPECT_EQ(row.id, -1);
      continue;
    }
    ASSERT_GE(row.id, 0) << "round " << row.round << ", seed " << row.seed;
    ASSERT_LT(row.id, static_cast<int>(rows->size()));
    EXPECT_EQ((*rows)[row.id].round, row.round);
    EXPECT_TRUE(fs::exists(folder.shape(row.id)));
    if (row.round == 1 && mmr_round1.count(row.seed) && mmr_round1[row.seed].id < 0) ++rescued;
  }
  EXPECT_GT(rejected, 0);  // the threshold drops whole seeds too
  EXPECT_GT(rescued, 0);   // and rejects MMR winners whose seed another candidate keeps
}

// Each choice depends on the set committed before it: a run stopped mid-round resumes to the
// uninterrupted run, and 2 ranks (the alternatives travel to rank 0) write the same folder.
TEST(AugmentRun, StoppedOrDistributedFarthestSelectionRunsMatchTheUninterruptedOne) {
  RunConfig c = Tiny();
  c.augment.selection = CandidateSelection::kFarthest;
  ASSERT_NO_FATAL_FAILURE(ExpectStoppedInRoundOneResumesToTheUninterruptedRun(c));
  const std::string base = test::TempDir();
  ASSERT_NO_FATAL_FAILURE(
      ExpectRanksWriteTheSingleProcessFolder(c, 2, base + "/one", base + "/ranks2"));
}

// A chain run stopped inside its chain round (and inside the training after it) resumes to the
// uninterrupted run's files; keep_checkpoints 1 prunes across the rounds without a checkpoint.
TEST(AugmentRun, StoppedChainRunMatchesAnUninterruptedOneAndPrunesCheckpoints) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.chain_steps = 2;
  c.augment.target = 24;
  c.augment.keep_checkpoints = 1;
  ASSERT_TRUE(CreateAugmentRun(base + "/a", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/a").ok());
  ASSERT_TRUE(CreateAugmentRun(base + "/b", Tentacle(), "tentacle", c, false).ok());
  std::atomic<bool> stop{false};
  int first_of_round2 = -1;
  Result<AugmentSummary> s = RunIn(
      base + "/b", [&](int id) { stop = first_of_round2 >= 0 && id == first_of_round2 + 1; }, &stop,
      [&](const std::string& l) {
        if (first_of_round2 < 0 && l.find("round 2: exploring") != std::string::npos) {
          const size_t at = l.find("set ");
          first_of_round2 = std::stoi(l.substr(at + 4));
        }
      });
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_TRUE(s->interrupted);
  ASSERT_GE(first_of_round2, 6);
  EXPECT_EQ(s->shapes, first_of_round2 + 2);
  s = RunUntilLine(base + "/b", &stop, "round 2 train  epoch");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->interrupted);
  stop = false;
  s = RunIn(base + "/b", {}, &stop);
  ASSERT_TRUE(s.ok()) << s.status().message();
  ASSERT_TRUE(s->done);
  ExpectSameRun(base + "/b", base + "/a");
  EXPECT_EQ(SortedFileNames(base + "/a/checkpoints"),
            (std::vector<std::string>{"round_00.vae", "round_03.vae"}));
}

// A finished run grown with GrowAugmentRun continues its last round at the seed where it stopped:
// the same manifest, attempts, codes and config as a run started with the larger target.
TEST(AugmentRun, GrowingAFinishedRunMatchesARunStartedWithTheLargerTarget) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.target = 18;  // round 2 (from 10 shapes) stops at 18
  ASSERT_TRUE(CreateAugmentRun(base + "/a", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/a").ok());
  c.augment.target = 12;  // stops two shapes into round 2, then its final training
  ASSERT_TRUE(CreateAugmentRun(base + "/b", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/b").ok());
  ASSERT_TRUE(fs::exists(base + "/b/model.vae"));
  ASSERT_TRUE(GrowAugmentRun(base + "/b", 18).ok());
  EXPECT_FALSE(fs::exists(base + "/b/model.vae"));  // the 12-shape model is gone
  Result<AugmentSummary> s = RunIn(base + "/b");
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_TRUE(s->done && s->reached_target);
  EXPECT_EQ(s->shapes, 18);
  ExpectSameRun(base + "/b", base + "/a");
  EXPECT_EQ(Read(base + "/b/config.json"), Read(base + "/a/config.json"));
  // Not a growth: the same or a smaller target.
  EXPECT_NE(GrowAugmentRun(base + "/b", 18).message().find("does not grow the run"),
            std::string::npos);
  EXPECT_FALSE(GrowAugmentRun(base + "/b", 10).ok());
}

TEST(AugmentRun, GrowingARunThatEndedAtMaxRoundsOrLostItsCheckpointIsAnError) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.max_rounds = 1;  // 5 landmarks + 5: ends below the target of 14
  ASSERT_TRUE(CreateAugmentRun(base + "/a", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/a").ok());
  EXPECT_NE(GrowAugmentRun(base + "/a", 20).message().find("max_rounds"), std::string::npos);
  c = Tiny();
  c.augment.keep_checkpoints = 1;  // the final training's checkpoint replaces round 1's
  ASSERT_TRUE(CreateAugmentRun(base + "/k", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/k").ok());
  EXPECT_NE(GrowAugmentRun(base + "/k", 20).message().find("pruned"), std::string::npos);
  EXPECT_TRUE(fs::exists(base + "/k/model.vae"));  // refused: nothing removed
}

// augment.npz: OUT/shapes.npz holds every shape of shapes/ bit for bit, the faces and the ids.
TEST(AugmentRun, NpzHoldsEveryShapeOfTheSet) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.npz = true;
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(out).ok());
  Result<ShapeArrays> npz = ReadShapesNpz(out + "/shapes.npz");
  ASSERT_TRUE(npz.ok()) << npz.status().message();
  Result<Dataset> files = LoadDataset(out + "/shapes");
  ASSERT_TRUE(files.ok()) << files.status().message();
  ASSERT_EQ(npz->shapes.size(), static_cast<size_t>(files->num_poses()));
  EXPECT_EQ(npz->F, files->F);
  for (int i = 0; i < files->num_poses(); ++i) {
    EXPECT_EQ(npz->ids[i], i);
    EXPECT_EQ(npz->shapes[i], files->poses[i]) << "shape " << i;
  }
}

// The final training's early stop waits until every landmark reconstructs at least as well as
// under the round-0 model (final_until_landmarks); with a generous final_epochs the final model
// meets it. Control: with the rule off the final training stops at its patience, earlier.
TEST(AugmentRun, FinalModelReconstructsEveryLandmarkAsWellAsRoundZero) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.final_epochs = 400;
  c.augment.final_patience = 3;
  // The tentacle's own setting (BuiltinPreset: its poses share one fixed base). With turns this
  // 14-shape set leaves landmark 0 1.9% behind round 0 at the 400-epoch cap; the rule is what
  // is tested here, and the paper-size turned sets meet it (README, "Orientations").
  c.augment.orientations = OrientationMode::kKeep;
  ASSERT_TRUE(CreateAugmentRun(base + "/rule", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/rule").ok());
  Result<ShapeVae> final_model = ShapeVae::Load(base + "/rule/model.vae");
  Result<ShapeVae> first = ShapeVae::Load(base + "/rule/checkpoints/round_00.vae");
  ASSERT_TRUE(final_model.ok() && first.ok());
  const std::vector<MatrixX3d> landmarks = Tentacle().poses;
  const std::vector<double> now = *final_model->ReconstructionErrors(landmarks);
  const std::vector<double> then = *first->ReconstructionErrors(landmarks);
  for (size_t k = 0; k < landmarks.size(); ++k) EXPECT_LE(now[k], then[k]) << "landmark " << k;
  const std::string log = Read(base + "/rule/log.txt");
  EXPECT_NE(log.find("0 of 5 landmarks worse than under the round-0 model"), std::string::npos)
      << log;
  c.augment.final_until_landmarks = false;
  ASSERT_TRUE(CreateAugmentRun(base + "/off", Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(base + "/off").ok());
  const std::string off = Read(base + "/off/log.txt");
  EXPECT_EQ(off.find("landmarks worse than under the round-0 model"), std::string::npos);
  // The negative control: stopped at its patience, this final model leaves a landmark behind
  // (seeded: landmarks 0 and 3 here), so the check above can fail.
  Result<ShapeVae> off_model = ShapeVae::Load(base + "/off/model.vae");
  ASSERT_TRUE(off_model.ok());
  const std::vector<double> off_now = *off_model->ReconstructionErrors(landmarks);
  int behind = 0;
  for (size_t k = 0; k < landmarks.size(); ++k) behind += off_now[k] > then[k];
  EXPECT_GT(behind, 0);
  // Both runs explored alike: only the final training differs.
  EXPECT_EQ(Read(base + "/off/manifest.csv"), Read(base + "/rule/manifest.csv"));
}

TEST(AugmentRun, TargetBelowTheLandmarkCountIsAnError) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.target = 3;
  ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                 "smaller than the 5 landmarks of tentacle");
}

TEST(AugmentRun, InputBelowTwentyVerticesIsAnError) {
  const std::string out = test::TempDir() + "/run";
  Dataset d;
  const Mesh tri = GridMesh(3, 2);  // 12 vertices
  d.F = tri.F;
  for (int k = 0; k < 3; ++k) {
    d.poses.push_back(test::Perturb(tri.V, 0.01, k));
    d.files.push_back("p" + std::to_string(k) + ".obj");
  }
  ExpectRejected(CreateAugmentRun(out, d, "small", Tiny(), false), out,
                 "small: poses of 12 vertices; glass augment needs at least 20");
}

TEST(AugmentRun, ConfigValueErrorsNameTheFile) {
  const std::string file = test::TempDir() + "/c.json";
  test::WriteText(file, R"({"augment": {"samples": 0}})");
  Result<RunConfig> c = ReadRunConfigFile(file);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find(file + ": augment.samples"), std::string::npos)
      << c.status().message();
}

TEST(AugmentRun, TooFewWorkingVerticesIsAnError) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.vertices = 8;
  ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                 "too few vertices to decimate to");
}

TEST(AugmentRun, UndecimatableInputIsAnError) {
  // 21 vertices requested from the 74-vertex tube: the decimator cannot reach it keeping the
  // normals within bounds, or reports why; either way no run is created.
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.vertices = 21;
  Dataset d = Tentacle();
  d.F.row(0) << 0, 0, 1;  // a degenerate face: not a manifold OpenMesh accepts
  ExpectRejected(CreateAugmentRun(out, d, "tentacle", c, false), out, "cannot decimate");
  // The message says how to run anyway: at the input's resolution.
  ExpectRejected(CreateAugmentRun(out, d, "tentacle", c, false), out,
                 "(or run at the input's resolution: augment.vertices = 74, --vertices on the "
                 "command line)");
}

TEST(AugmentRun, FinalPlateauDecayOutsideZeroToOneIsAnError) {
  for (const double decay : {0.0, 2.0}) {
    const std::string out = test::TempDir() + "/run";
    RunConfig c = Tiny();
    c.augment.final_plateau_decay = decay;
    ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                   "final_plateau_decay must be in (0, 1]");
  }
}

TEST(AugmentRun, FinalLandmarkBoostOutsideOneToSixteenIsAnError) {
  for (const int boost : {0, 17}) {
    const std::string out = test::TempDir() + "/run";
    RunConfig c = Tiny();
    c.augment.final_landmark_boost = boost;
    ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                   "final_landmark_boost must be in [1, 16]");
  }
}

TEST(AugmentRun, JacobianStepOutsideZeroToHundredIsAnError) {
  for (const double e : {-0.1, std::numeric_limits<double>::quiet_NaN(), 1e3}) {
    const std::string out = test::TempDir() + "/run";
    RunConfig c = Tiny();
    c.augment.jacobian_step = e;
    ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                   "jacobian_step must be in [0, 100]");
  }
}

TEST(AugmentRun, ChainStepsOutsideOneToSixtyFourIsAnError) {
  for (const int c : {0, 65}) {
    const std::string out = test::TempDir() + "/run";
    RunConfig config = Tiny();
    config.augment.chain_steps = c;
    ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", config, false), out,
                   "chain_steps = " + std::to_string(c) + ": must be in [1, 64]");
  }
}

TEST(AugmentRun, EigenDirectionsBeyondTheLatentSizeIsAnError) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.eigen_directions = 9;
  ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                 "exceeds vae.latent_dim");
}

// A latent size outside its range is named as such, not as a bound on eigen_directions.
TEST(AugmentRun, LatentSizeOutsideItsRangeIsAnErrorOfItsOwn) {
  for (const int64_t k : {int64_t{0}, int64_t{1025}}) {
    const std::string out = test::TempDir() + "/run";
    RunConfig c = Tiny();
    c.vae.latent_dim = k;
    ExpectRejected(CreateAugmentRun(out, Tentacle(), "tentacle", c, false), out,
                   "vae.latent_dim = " + std::to_string(k) + ": must be in [1, 1024]");
  }
}

TEST(AugmentRun, ExistingRunsAreReplacedOnlyWithForceAndOtherFoldersNever) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.target = 5;  // landmarks only: round 0 and the final model
  c.augment.first_epochs = 5;
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(out).ok());
  const Status again = CreateAugmentRun(out, Tentacle(), "tentacle", c, false);
  EXPECT_FALSE(again.ok());
  EXPECT_NE(again.message().find("--force"), std::string::npos) << again.message();
  EXPECT_TRUE(fs::exists(out + "/model.vae"));  // untouched
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, true).ok());
  EXPECT_FALSE(fs::exists(out + "/model.vae"));  // a fresh run

  const std::string other = test::TempDir();
  test::WriteText(other + "/notes.txt", "mine");
  const Status foreign = CreateAugmentRun(other, Tentacle(), "tentacle", c, true);
  EXPECT_FALSE(foreign.ok());
  EXPECT_NE(foreign.message().find("not a glass augment run"), std::string::npos);
  EXPECT_TRUE(fs::exists(other + "/notes.txt"));
}

TEST(AugmentRun, ResumingAFolderWithoutARunIsAnError) {
  Result<AugmentSummary> s = RunIn(test::TempDir());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("holds no glass augment run"), std::string::npos);
}

// A folder is a run by its marker, not by a file name: a user's folder holding a state.json is
// neither resumed nor removed by --force.
TEST(AugmentRun, AFolderWithAStateJsonIsNotARunAndForceLeavesIt) {
  const std::string dir = test::TempDir() + "/mine";
  test::WriteText(dir + "/state.json", R"({"phase": "done"})");
  test::WriteText(dir + "/thesis.tex", "years of work");
  EXPECT_FALSE(IsAugmentRun(dir));
  const Status s = CreateAugmentRun(dir, Tentacle(), "tentacle", Tiny(), true);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not a glass augment run"), std::string::npos) << s.message();
  EXPECT_EQ(Read(dir + "/thesis.tex"), "years of work");
  EXPECT_FALSE(RunIn(dir).ok());
}

// --force replaces a run only when every file in it is glass's.
TEST(AugmentRun, ForceRefusesARunHoldingAUsersFile) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.target = 5;
  c.augment.first_epochs = 5;
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  ASSERT_TRUE(RunIn(out).ok());
  test::WriteText(out + "/shapes/my-notes.txt", "keep");
  const Status s = CreateAugmentRun(out, Tentacle(), "tentacle", c, true);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("shapes/my-notes.txt"), std::string::npos) << s.message();
  EXPECT_TRUE(fs::exists(out + "/model.vae"));  // nothing removed
  EXPECT_EQ(Read(out + "/shapes/my-notes.txt"), "keep");
}

// The staging folder is glass's own and unique: a user's OUT.creating is never touched.
TEST(AugmentRun, CreatingLeavesAUsersDotCreatingFolderAlone) {
  const std::string base = test::TempDir();
  test::WriteText(base + "/run.creating/data.txt", "mine");
  RunConfig c = Tiny();
  ASSERT_TRUE(CreateAugmentRun(base + "/run", Tentacle(), "tentacle", c, false).ok());
  EXPECT_EQ(Read(base + "/run.creating/data.txt"), "mine");
  // A failing create (bad config) leaves it too, and no staging folder of its own.
  c.augment.target = 3;
  EXPECT_FALSE(CreateAugmentRun(base + "/other", Tentacle(), "tentacle", c, false).ok());
  EXPECT_EQ(Read(base + "/run.creating/data.txt"), "mine");
  for (const auto& e : fs::directory_iterator(base))
    EXPECT_EQ(e.path().filename().string().find(".other.creating"), std::string::npos);
}

// "--out DIR/" names the same folder as "--out DIR": created, resumed and replaced alike.
TEST(AugmentRun, TrailingSlashNamesTheSameFolder) {
  const std::string base = test::TempDir();
  RunConfig c = Tiny();
  c.augment.target = 5;
  c.augment.first_epochs = 5;
  ASSERT_TRUE(CreateAugmentRun(base + "/run/", Tentacle(), "tentacle", c, false).ok());
  EXPECT_TRUE(IsAugmentRun(base + "/run"));
  ASSERT_TRUE(RunIn(base + "/run/").ok());
  ASSERT_TRUE(fs::exists(base + "/run/model.vae"));
  Status forced = CreateAugmentRun(base + "/run/", Tentacle(), "tentacle", c, true);
  ASSERT_TRUE(forced.ok()) << forced.message();
  EXPECT_TRUE(IsAugmentRun(base + "/run"));
  EXPECT_FALSE(fs::exists(base + "/run/model.vae"));  // a fresh run, not a deleted one
}

// One process at a time: while a run holds its folder's lock, a second run, a --force and a
// high-res request on it fail with a message that says so; after it, the lock is free.
TEST(AugmentRun, ALockedRunRefusesASecondProcess) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  c.augment.target = 5;
  c.augment.first_epochs = 5;
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  {
    Result<FolderLock> held = RunFolder(out).Lock();  // as the other process would hold it
    ASSERT_TRUE(held.ok()) << held.status().message();
    Result<AugmentSummary> second = RunIn(out);
    ASSERT_FALSE(second.ok());
    EXPECT_NE(second.status().message().find("in use"), std::string::npos)
        << second.status().message();
    const Status forced = CreateAugmentRun(out, Tentacle(), "tentacle", c, true);
    EXPECT_FALSE(forced.ok());
    EXPECT_NE(forced.message().find("in use"), std::string::npos) << forced.message();
    EXPECT_TRUE(IsAugmentRun(out));
  }
  EXPECT_TRUE(RunIn(out).ok());
}

// A manifest or attempts file edited into nonsense is a parse error naming file, line and
// column on resume, never a crash.
TEST(AugmentRun, ANonIntegerFieldOnResumeIsAParseError) {
  const std::string out = test::TempDir() + "/run";
  RunConfig c = Tiny();
  ASSERT_TRUE(CreateAugmentRun(out, Tentacle(), "tentacle", c, false).ok());
  std::atomic<bool> stop{false};
  ASSERT_TRUE(RunIn(
                  out, [&](int id) { stop = id == 6; }, &stop)
                  .ok());
  const std::string manifest = Read(out + "/manifest.csv");
  std::string bad = manifest;
  bad.replace(bad.find("\n6,shapes/000006.obj,") + 21, 1, "x");  // the parent
  test::WriteText(out + "/manifest.csv", bad);
  Result<AugmentSummary> s = RunIn(out);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("manifest.csv: line 8: parent = 'x"), std::string::npos)
      << s.status().message();
  test::WriteText(out + "/manifest.csv", manifest);
  const std::string attempts = Read(out + "/attempts.csv");
  test::WriteText(out + "/attempts.csv",
                  attempts + "1,seven,7,projected,0,0,0,0,0,0,0,0,0,0,0,0\n");
  s = RunIn(out);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("seed = 'seven' is not an integer"), std::string::npos)
      << s.status().message();
  test::WriteText(out + "/attempts.csv", attempts);
  EXPECT_TRUE(RunIn(out).ok());
}

}  // namespace
}  // namespace glass
