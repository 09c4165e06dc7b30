// glass eval as a user runs it: on a folder, on a model, on an augment run, and bad input.
#include <gtest/gtest.h>

#include <filesystem>

#include "eval/metrics.h"
#include "io/atomic_file.h"
#include "io/config.h"
#include "io/dataset.h"
#include "io/mesh_io.h"
#include "shapes/tentacle.h"
#include "test_util.h"

namespace glass {
namespace {

using test::RunGlass;
namespace fs = std::filesystem;

// The small tentacle poses written to DIR/poses; returns that folder.
std::string Poses(const std::string& dir, int rings = 9) {
  const std::string out = dir + "/poses" + std::to_string(rings);
  fs::create_directories(out);
  const PoseSet set = TentaclePoses(rings, 8);
  for (size_t p = 0; p < set.poses.size(); ++p)
    EXPECT_TRUE(WriteMesh(out + "/" + set.names[p] + ".obj", {set.poses[p], set.F}).ok());
  return out;
}

TEST(CliEval, FolderAgainstItselfHasZeroCoverageAndWritesJson) {
  const std::string dir = test::TempDir(), poses = Poses(dir);
  const auto r =
      RunGlass("eval --generated " + poses + " --holdout " + poses + " --out " + dir + "/m.json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("coverage 0 "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("generation smoothness"), std::string::npos);
  EXPECT_NE(r.output.find("extent (diagonal / sqrt(area) per shape): min "), std::string::npos);
  Result<std::string> json = ReadFileToString(dir + "/m.json");
  ASSERT_TRUE(json.ok());
  EXPECT_NE(json->find("\"coverage\": 0"), std::string::npos) << *json;
  EXPECT_NE(json->find("\"holdout_count\": 5"), std::string::npos);
}

TEST(CliEval, AugmentRunWithItsModelLandmarksAndASequence) {
  const std::string dir = test::TempDir(), poses = Poses(dir);
  test::WriteText(dir + "/c.json", R"({
    "vae": {"latent_dim": 8, "encoder_hidden": [64], "decoder_hidden": [64, 128]},
    "train": {"epochs": 20, "batch_size": 8, "patience": 0},
    "augment": {"target": 9, "first_epochs": 100, "max_round_steps": 20, "threads": 2}})");
  const auto run =
      RunGlass("augment --data " + poses + " --out " + dir + "/run --config " + dir + "/c.json");
  ASSERT_EQ(run.code, 0) << run.output;
  const auto r = RunGlass("eval --generated " + dir + "/run --holdout " + poses + " --sequence " +
                          poses + " --keyframes 0,2,4");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("augmented set, 9 shapes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("interpolation (10 pairs)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("extrapolation (10 pairs)"), std::string::npos);
  EXPECT_NE(r.output.find("sequence (2 frames predicted)"), std::string::npos);
  // The run's model, sampled.
  const auto m = RunGlass("eval --generated " + dir + "/run/model.vae --holdout " + poses +
                          " --samples 50 --scale 0.1");
  ASSERT_EQ(m.code, 0) << m.output;
  EXPECT_NE(m.output.find("model samples"), std::string::npos) << m.output;
  EXPECT_NE(m.output.find("50 shapes"), std::string::npos);
}

TEST(CliEval, HoldoutOfAnotherResolutionNeedsAMap) {
  const std::string dir = test::TempDir();
  const auto r = RunGlass("eval --generated " + Poses(dir) + " --holdout " + Poses(dir, 11));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("--map"), std::string::npos) << r.output;
}

TEST(CliBaseline, EveryMethodWritesTheLandmarksAndTheRequestedShapes) {
  const std::string dir = test::TempDir(), poses = Poses(dir);
  for (const char* method : {"interp", "interp-energy", "arap-interp"}) {
    const std::string out = dir + "/" + method;
    const auto r = RunGlass(std::string("baseline --method ") + method + " --data " + poses +
                            " --count 12 --out " + out);
    ASSERT_EQ(r.code, 0) << r.output;
    Result<Dataset> d = LoadDataset(out);
    ASSERT_TRUE(d.ok()) << d.status().message();
    EXPECT_EQ(d->num_poses(), 5 + 12) << method;
  }
  const auto bad =
      RunGlass("baseline --method nearest --data " + poses + " --count 3 --out " + dir + "/x");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("use one of interp, interp-energy, arap-interp"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir + "/x"));
}

// The built-in names read anywhere a dataset is: the landmarks cover the poses between them
// (no file written), but not at 0; an unknown built-in name is an error naming it.
// Sets made in memory before they are scored or written are bounded first (4 GB of positions).
TEST(CliEvalBadInput, SampleBaselineAndFrameCountsThatCannotFitInMemory) {
  const std::string dir = test::TempDir();
  const auto b = RunGlass(
      "baseline --method interp --data builtin:tentacle --count 2000000000 "
      "--out " +
      dir + "/b");
  EXPECT_EQ(b.code, 2) << b.output;
  EXPECT_NE(b.output.find("--count = 2000000000: 2000000000 shapes of 786 vertices need"),
            std::string::npos)
      << b.output;
  EXPECT_FALSE(fs::exists(dir + "/b"));
  const std::string poses = Poses(dir);
  const auto train = RunGlass("train --data " + poses + " --out " + dir +
                              "/m.vae --latent 4 --epochs 1 --threads 1");
  ASSERT_EQ(train.code, 0) << train.output;
  const auto e =
      RunGlass("eval --generated " + dir + "/m.vae --holdout " + poses + " --samples 2000000000");
  EXPECT_EQ(e.code, 2) << e.output;
  EXPECT_NE(e.output.find("--samples = 2000000000: 2000000000 shapes of"), std::string::npos)
      << e.output;
  EXPECT_NE(e.output.find("at most 4 GB at a time"), std::string::npos) << e.output;
  const std::vector<std::string> names = TentaclePoses(9, 8).names;
  const auto i = RunGlass("interpolate --model " + dir + "/m.vae --from " + poses + "/" + names[0] +
                          ".obj --to " + poses + "/" + names[1] +
                          ".obj --frames 2000000000 --out " + dir + "/i");
  EXPECT_EQ(i.code, 2) << i.output;
  EXPECT_NE(i.output.find("--frames = 2000000000: 2000000000 shapes of"), std::string::npos)
      << i.output;
  EXPECT_FALSE(fs::exists(dir + "/i"));
}

// A bad --sequence or --keyframes fails before the generated set is scored (no metric printed).
TEST(CliEvalBadInput, BadSequenceFailsBeforeTheMetrics) {
  const std::string dir = test::TempDir(), poses = Poses(dir);
  const auto no_model = RunGlass("eval --generated " + poses + " --holdout " + poses +
                                 " --sequence " + poses + " --keyframes 0,2");
  EXPECT_EQ(no_model.code, 2) << no_model.output;
  EXPECT_NE(no_model.output.find("--sequence needs a model"), std::string::npos) << no_model.output;
  EXPECT_EQ(no_model.output.find("coverage"), std::string::npos) << no_model.output;
  const auto train = RunGlass("train --data " + poses + " --out " + dir +
                              "/m.vae --latent 4 --epochs 1 --threads 1");
  ASSERT_EQ(train.code, 0) << train.output;
  const auto bad_keys = RunGlass("eval --generated " + dir + "/m.vae --holdout " + poses +
                                 " --samples 4 --sequence " + poses + " --keyframes 0,99");
  EXPECT_EQ(bad_keys.code, 1) << bad_keys.output;
  EXPECT_NE(bad_keys.output.find("keyframes must be ascending indices"), std::string::npos)
      << bad_keys.output;
  EXPECT_EQ(bad_keys.output.find("coverage"), std::string::npos) << bad_keys.output;
}

TEST(CliEval, BuiltInTentacleBetweenPosesAsTheHoldout) {
  const auto r = RunGlass("eval --generated builtin:tentacle --holdout builtin:tentacle-between");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("holdout 30,"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(built-in dataset, 5 shapes"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("coverage 0 "), std::string::npos) << r.output;
  const auto self =
      RunGlass("eval --generated builtin:tentacle-between --holdout builtin:tentacle-between");
  ASSERT_EQ(self.code, 0) << self.output;
  EXPECT_NE(self.output.find("coverage 0 "), std::string::npos) << self.output;
  const auto bad = RunGlass("eval --generated builtin:tentacle --holdout builtin:octopus");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("builtin:octopus: no such file, and not a built-in dataset"),
            std::string::npos)
      << bad.output;
}

TEST(CliEval, RigidAlignmentCoversAQuarterTurnedCopyThatRawCoverageMisses) {
  const std::string dir = test::TempDir(), poses = Poses(dir), turned = dir + "/turned";
  fs::create_directories(turned);
  const Eigen::Matrix3d R = test::QuarterTurnZ();  // keeps each box's diagonal (metrics.h)
  const PoseSet set = TentaclePoses(9, 8);
  for (size_t p = 0; p < set.poses.size(); ++p)
    ASSERT_TRUE(WriteMesh(turned + "/" + set.names[p] + ".obj",
                          {MatrixX3d(set.poses[p] * R.transpose()), set.F})
                    .ok());
  auto coverage = [&](const std::string& align) {
    const std::string json = dir + "/" + align + ".json";
    const auto r = RunGlass("eval --generated " + turned + " --holdout " + poses + " --alignment " +
                            align + " --out " + json);
    EXPECT_EQ(r.code, 0) << r.output;
    Result<ConfigNode> node = ConfigNode::ReadFile(json);
    EXPECT_TRUE(node.ok());
    std::string written;
    double c = -1;
    EXPECT_TRUE(node->Read("alignment", &written).ok());
    EXPECT_EQ(written, align);
    EXPECT_TRUE(node->Read("coverage", &c).ok());
    std::vector<double> nearest;  // one per holdout pose, their mean the coverage
    EXPECT_TRUE(node->Read("coverage_nearest", &nearest).ok());
    EXPECT_EQ(nearest.size(), 5u);
    double mean = 0;
    for (double d : nearest) mean += d / 5;
    EXPECT_NEAR(mean, c, 1e-15);
    EXPECT_NE(r.output.find("farthest holdout shape: "), std::string::npos) << r.output;
    return c;
  };
  EXPECT_GT(coverage("none"), 0.01);
  EXPECT_LT(coverage("rigid"), 1e-12);
  const auto bad =
      RunGlass("eval --generated " + turned + " --holdout " + poses + " --alignment affine");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("--alignment 'affine': not one of none, rigid"), std::string::npos)
      << bad.output;
}

TEST(CliEval, SmoothnessScaleAreaScoresEveryPoseAtUnitAreaAndIsWritten) {
  const std::string dir = test::TempDir(), poses = Poses(dir);
  const PoseSet set = TentaclePoses(9, 8);
  auto smoothness = [&](const std::string& scale, std::string* written) {
    const std::string json = dir + "/" + scale + ".json";
    const auto r = RunGlass("eval --generated " + poses + " --holdout " + poses +
                            " --smoothness-scale " + scale + " --out " + json);
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(r.output.find("(each pose at unit area)") != std::string::npos, scale == "area")
        << r.output;
    Result<ConfigNode> node = ConfigNode::ReadFile(json);
    EXPECT_TRUE(node.ok());
    double g = -1;
    EXPECT_TRUE(node->Read("smoothness_scale", written).ok());
    EXPECT_TRUE(node->Read("generation_smoothness", &g).ok());
    return g;
  };
  std::string written;
  const double area = smoothness("area", &written);
  EXPECT_EQ(written, "area");
  EXPECT_NEAR(area, MeanMeshSmoothness(set.poses, set.F, SmoothnessScale::kArea), 1e-9 * area);
  const double diagonal = smoothness("diagonal", &written);
  EXPECT_EQ(written, "diagonal");
  EXPECT_NEAR(diagonal, MeanMeshSmoothness(set.poses, set.F), 1e-9 * diagonal);
  EXPECT_GT(std::abs(area / diagonal - 1.0), 0.01);  // the tentacle's box is not its area
  const auto bad =
      RunGlass("eval --generated " + poses + " --holdout " + poses + " --smoothness-scale volume");
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.output.find("--smoothness-scale 'volume': not one of diagonal, area"),
            std::string::npos)
      << bad.output;
}

TEST(CliEval, BadArgumentsAreRejected) {
  const std::string dir = test::TempDir(), poses = Poses(dir);
  EXPECT_NE(RunGlass("eval --holdout " + poses).output.find("missing --generated"),
            std::string::npos);
  const auto seq =
      RunGlass("eval --generated " + poses + " --holdout " + poses + " --sequence " + poses);
  EXPECT_NE(seq.code, 0);
  EXPECT_NE(seq.output.find("go together"), std::string::npos) << seq.output;
  const auto model = RunGlass("eval --generated " + dir + "/missing.vae --holdout " + poses);
  EXPECT_NE(model.code, 0);
  EXPECT_NE(model.output.find("missing.vae"), std::string::npos) << model.output;
}

}  // namespace
}  // namespace glass
