// glass augment as a user runs it: flags and config, the built-in dataset, a run killed with
// SIGKILL and resumed, and one test per bad input (each before any work starts).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "augment/run_folder.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/mesh_io.h"
#include "shapes/tentacle.h"
#include "test_util.h"

namespace glass {
namespace {

using test::RunGlass;
namespace fs = std::filesystem;

const char* kTiny = R"({
  "vae": {"latent_dim": 8, "encoder_hidden": [64], "decoder_hidden": [64, 128]},
  "train": {"epochs": 20, "batch_size": 8, "patience": 0},
  "augment": {"target": 14, "first_epochs": 150, "max_round_steps": 40, "threads": 2, "seed": 3}
})";

using Fixture = test::TentacleFixture;
Fixture Make() { return test::MakeTentacleFixture(kTiny); }

std::string Read(const std::string& path) {
  Result<std::string> s = ReadFileToString(path);
  return s.ok() ? *s : "<unreadable " + path + ">";
}

// A landmark file copied under another name is said to be one (landmark spacing 0 otherwise
// surfaces only in glass eval's novelty line); the run goes on.
TEST(CliAugment, ACopiedLandmarkIsAWarning) {
  const Fixture s = Make();
  std::filesystem::copy_file(s.data + "/curl.obj", s.data + "/curl-copy.obj");
  const auto r = RunGlass("augment --data " + s.data + " --out " + s.dir + "/out --config " +
                          s.config + " --target 7 --no-final-training");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("glass augment: warning: landmarks " + s.data + "/curl-copy.obj and " +
                          s.data + "/curl.obj are the same pose"),  // in the folder's order
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("hook.obj are the same pose"), std::string::npos) << r.output;
}

TEST(CliAugment, RunsWithConfigAndFlagsAndWritesTheResolvedConfig) {
  const Fixture s = Make();
  const auto r = RunGlass("augment --data " + s.data + " --out " + s.dir + "/out --config " +
                          s.config + " --target 9 --samples 2 --no-final-training");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("9 shapes (5 landmarks + 4 generated)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("round 1"), std::string::npos);
  EXPECT_NE(r.output.find("set 9/9"), std::string::npos) << r.output;
  const std::string config = Read(s.dir + "/out/config.json");
  EXPECT_NE(config.find("\"target\": 9"), std::string::npos) << config;
  EXPECT_NE(config.find("\"samples\": 2"), std::string::npos);
  EXPECT_NE(config.find("\"final_training\": false"), std::string::npos);
  EXPECT_NE(config.find("\"latent_dim\": 8"), std::string::npos);
  Result<Dataset> set = LoadDataset(s.dir + "/out/shapes");
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->num_poses(), 9);
  EXPECT_TRUE(fs::exists(s.dir + "/out/model.vae"));
}

TEST(CliAugment, RunsOnTheBuiltInDatasetWithoutData) {
  const Fixture s = Make();
  const auto r = RunGlass("augment --out " + s.dir + "/out --config " + s.config +
                          " --target 7 --first-epochs 20 --max-round-steps 10");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("builtin:tentacle"), std::string::npos) << r.output;
  Result<Dataset> set = LoadDataset(s.dir + "/out/shapes");
  ASSERT_TRUE(set.ok()) << set.status().message();
  EXPECT_EQ(set->num_poses(), 7);
  EXPECT_EQ(set->num_vertices(), 786);
  // The built-in preset's chains (scripts/sweep_tentacle.sh), under the flags given.
  const std::string config = Read(s.dir + "/out/config.json");
  EXPECT_NE(config.find("\"chain_steps\": 8"), std::string::npos) << config;
  EXPECT_NE(config.find("\"max_rounds\": 60"), std::string::npos) << config;
  EXPECT_NE(config.find("\"target\": 7"), std::string::npos) << config;
}

TEST(CliAugment, KilledRunResumesToTheUninterruptedResult) {
  const Fixture s = Make();
  const auto whole =
      RunGlass("augment --data " + s.data + " --out " + s.dir + "/a --config " + s.config);
  ASSERT_EQ(whole.code, 0) << whole.output;
  // SIGKILL once the manifest holds the landmarks and a few new shapes: mid-round, wherever the
  // process happens to be (writing a file, training, projecting).
  const std::string b = s.dir + "/b";
  const std::string script = "( " + std::string(GLASS_BINARY) + " augment --data " + s.data +
                             " --out " + b + " --config " + s.config +
                             " >/dev/null 2>&1 & pid=$!; for i in $(seq 1 2400); do "
                             "n=$(cat " +
                             b +
                             "/manifest.csv 2>/dev/null | wc -l); "
                             "[ \"$n\" -ge 9 ] && break; sleep 0.025; done; "
                             "kill -9 $pid; wait $pid; exit 0 )";
  ASSERT_EQ(std::system(script.c_str()), 0);
  ASSERT_TRUE(fs::exists(b + "/state.json"));
  ASSERT_FALSE(fs::exists(b + "/model.vae")) << "the run finished before the kill";
  const auto again = RunGlass("augment --data " + s.data + " --out " + b + " --config " + s.config);
  EXPECT_NE(again.code, 0);
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  // Resumed on one thread (the run used two): the same bytes.
  const auto resumed = RunGlass("augment --out " + b + " --resume --threads 1");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_EQ(Read(b + "/manifest.csv"), Read(s.dir + "/a/manifest.csv"));
  EXPECT_EQ(Read(b + "/codes.csv"), Read(s.dir + "/a/codes.csv"));
  // A finished folder is not overwritten without --force.
  const auto rerun = RunGlass("augment --data " + s.data + " --out " + b + " --config " + s.config);
  EXPECT_NE(rerun.code, 0);
  EXPECT_NE(rerun.output.find("--force"), std::string::npos) << rerun.output;
  EXPECT_EQ(Read(b + "/manifest.csv"), Read(s.dir + "/a/manifest.csv"));
}

// --resume --target N grows a finished run: the same manifest as a run started with N.
TEST(CliAugment, ResumeWithALargerTargetGrowsAFinishedRun) {
  const Fixture s = Make();
  const auto whole = RunGlass("augment --data " + s.data + " --out " + s.dir + "/a --config " +
                              s.config + " --target 18");
  ASSERT_EQ(whole.code, 0) << whole.output;
  const auto small =
      RunGlass("augment --data " + s.data + " --out " + s.dir + "/b --config " + s.config);
  ASSERT_EQ(small.code, 0) << small.output;
  const auto grown = RunGlass("augment --out " + s.dir + "/b --resume --target 18");
  ASSERT_EQ(grown.code, 0) << grown.output;
  EXPECT_NE(grown.output.find("18 shapes"), std::string::npos) << grown.output;
  EXPECT_EQ(Read(s.dir + "/b/manifest.csv"), Read(s.dir + "/a/manifest.csv"));
  EXPECT_EQ(Read(s.dir + "/b/codes.csv"), Read(s.dir + "/a/codes.csv"));
  const auto again = RunGlass("augment --out " + s.dir + "/b --resume --target 18");
  EXPECT_EQ(again.code, 1);
  EXPECT_NE(again.output.find("does not grow the run"), std::string::npos) << again.output;
}

// Two processes on one folder: while a run holds it, a concurrent --resume stops at once with a
// clear message (exit 1) instead of both writing the manifest; the first run finishes alone with
// unique ids.
TEST(CliAugment, AConcurrentResumeOfARunningRunIsRefused) {
  const Fixture s = Make();
  const std::string out = s.dir + "/out";
  const std::string glass = GLASS_BINARY;
  // The first run in the background (a long round 0), the second once the first holds the lock.
  const auto r = test::RunGlass("augment --data " + s.data + " --out " + out + " --config " +
                                s.config + " --first-epochs 3000 > " + s.dir +
                                "/first.log 2>&1 & first=$!; "
                                "for i in $(seq 600); do grep -q 'round 0 train' " +
                                out + "/log.txt 2>/dev/null && break; sleep 0.1; done; " + glass +
                                " augment --out " + out +
                                " --resume 2>&1; code=$?; wait $first; echo first=$?; exit $code");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("in use: another glass process holds its lock"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("first=0"), std::string::npos) << r.output;
  Result<std::vector<ManifestRow>> rows = RunFolder(out).ReadManifest(4, 8);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  EXPECT_EQ(rows->size(), 14u);  // ids 0…13 once each (ReadManifest checks the order)
}

// Bad input: a clear message naming the problem, exit code ≠ 0, and no output folder.
void ExpectFails(const std::string& args, const std::string& out, const std::string& what) {
  const auto r = RunGlass(args);
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << args;
}

TEST(CliAugment, MixedTopologiesAreRejected) {
  const Fixture s = Make();
  const PoseSet other = TentaclePoses(10, 8);
  ASSERT_TRUE(WriteMesh(s.data + "/zz.obj", {other.poses[0], other.F}).ok());
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out", s.dir + "/out", "zz.obj");
}

TEST(CliAugment, UnreadableFilesAreRejected) {
  const Fixture s = Make();
  test::WriteText(s.data + "/broken.obj", "v 1 2\nf 1 2 3\n");
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out", s.dir + "/out",
              "broken.obj");
}

TEST(CliAugment, NanCoordinatesAreRejected) {
  const Fixture s = Make();
  const PoseSet set = TentaclePoses(9, 8);
  MatrixX3d V = set.poses[0];
  V(3, 1) = NAN;
  std::string obj;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    obj += "v " + std::to_string(V(i, 0)) + " " + (i == 3 ? "nan" : std::to_string(V(i, 1))) + " " +
           std::to_string(V(i, 2)) + "\n";
  for (Eigen::Index f = 0; f < set.F.rows(); ++f)
    obj += "f " + std::to_string(set.F(f, 0) + 1) + " " + std::to_string(set.F(f, 1) + 1) + " " +
           std::to_string(set.F(f, 2) + 1) + "\n";
  test::WriteText(s.data + "/curl.obj", obj);
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out", s.dir + "/out", "curl.obj");
}

TEST(CliAugment, TargetBelowTheLandmarksIsRejected) {
  const Fixture s = Make();
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out --target 4", s.dir + "/out",
              "smaller than the 5 landmarks");
}

TEST(CliAugment, TooFewVerticesIsRejected) {
  const Fixture s = Make();
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out --vertices 5", s.dir + "/out",
              "too few vertices to decimate to");
}

TEST(CliAugment, BadFlagValuesAreRejected) {
  const Fixture s = Make();
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out --delta abc", s.dir + "/out",
              "delta");
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out --candidates best",
              s.dir + "/out", "--candidates 'best': use residual, decoded");
  ExpectFails("augment --data " + s.data + " --out " + s.dir + "/out --projection-solver x",
              s.dir + "/out", "--projection-solver 'x': use local-global, newton, ceres");
  test::WriteText(s.dir + "/bad.json", R"({"augment": {"taget": 10}})");
  ExpectFails(
      "augment --data " + s.data + " --out " + s.dir + "/out --config " + s.dir + "/bad.json",
      s.dir + "/out", "taget");
}

TEST(CliAugment, ResumeTakesNoSettingsAndNeedsARun) {
  const Fixture s = Make();
  ExpectFails("augment --out " + s.dir + "/out --resume", s.dir + "/out", "no glass augment run");
  ExpectFails("augment --out " + s.dir + "/out --resume --seed 10", s.dir + "/out", "not --seed");
}

TEST(CliAugment, ForeignOutputFolderIsNeverTouched) {
  const Fixture s = Make();
  fs::create_directories(s.dir + "/mine");
  test::WriteText(s.dir + "/mine/notes.txt", "keep");
  const auto r = RunGlass("augment --data " + s.data + " --out " + s.dir + "/mine --force");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("not a glass augment run"), std::string::npos) << r.output;
  EXPECT_EQ(Read(s.dir + "/mine/notes.txt"), "keep");
}

}  // namespace
}  // namespace glass
