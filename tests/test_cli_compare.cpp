// glass compare as a user runs it: a small compare end to end, its tables over folders, resume
// rules, and bad arguments.
#include <gtest/gtest.h>

#include <filesystem>

#include "augment/options.h"
#include "io/atomic_file.h"
#include "io/config.h"
#include "io/mesh_io.h"
#include "shapes/tentacle.h"
#include "test_util.h"

namespace glass {
namespace {

using test::RunGlass;
namespace fs = std::filesystem;

// Tentacle poses 0–2 as landmarks, 3–4 as holdout (7 rings × 8 around: 56 vertices).
void WriteSplit(const std::string& dir) {
  const PoseSet set = TentaclePoses(7, 8);
  for (const char* sub : {"/landmarks", "/holdout"}) fs::create_directories(dir + sub);
  for (size_t p = 0; p < set.poses.size(); ++p)
    EXPECT_TRUE(WriteMesh(dir + (p < 3 ? "/landmarks/" : "/holdout/") + set.names[p] + ".obj",
                          {set.poses[p], set.F})
                    .ok());
}

const char* kTiny =
    " --latent 4 --first-epochs 30 --max-round-steps 10 --max-rounds 1 --target 6"
    " --augmented-steps 20 --samples 10 --threads 1";

TEST(CliCompare, SmallCompareWritesTablesAndResumesNothingWhenDone) {
  const std::string dir = test::TempDir();
  WriteSplit(dir);
  const std::string out = dir + "/cmp";
  const auto r = RunGlass("compare --data " + dir + "/landmarks --holdout " + dir +
                          "/holdout --out " + out + " --methods vanilla,interp,glass" + kTiny);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("[1/3] vanilla"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[3/3] glass done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("| landmarks | 1.00 / 1.00 |"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out + "/tables.md"));
  EXPECT_TRUE(fs::exists(out + "/metrics.csv"));
  // Done: --resume only rewrites the tables.
  const auto again = RunGlass("compare --out " + out + " --resume");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("training"), std::string::npos) << again.output;
  // A second invocation without --resume or --force refuses.
  const auto twice = RunGlass("compare --data " + dir + "/landmarks --holdout " + dir +
                              "/holdout --out " + out + kTiny);
  EXPECT_EQ(twice.code, 1);  // the folder's state, not the command line
  EXPECT_NE(twice.output.find("--resume"), std::string::npos);
  // Tables over two folders (the same one twice): two rows.
  const auto tables = RunGlass("compare --tables " + out + " " + out + " --md " + dir + "/t.md");
  ASSERT_EQ(tables.code, 0) << tables.output;
  Result<std::string> md = ReadFileToString(dir + "/t.md");
  ASSERT_TRUE(md.ok());
  EXPECT_EQ(*md + "", tables.output);
}

// --samples is the compare's decodes per VAE method; GLASS's candidates per seed (augment.samples,
// also a field named samples) keep their value. --target sets both structs' target.
TEST(CliCompare, SamplesFlagIsTheComparesAndLeavesGlassCandidatesAlone) {
  const std::string dir = test::TempDir();
  WriteSplit(dir);
  const std::string out = dir + "/cmp";
  const auto r =
      RunGlass("compare --data " + dir + "/landmarks --holdout " + dir + "/holdout --out " + out +
               " --methods landmarks --samples 50 --target 9 --threads 1");
  ASSERT_EQ(r.code, 0) << r.output;
  Result<ConfigNode> root = ConfigNode::ReadFile(out + "/compare.json");
  ASSERT_TRUE(root.ok()) << root.status().message();
  int compare_samples = 0, augment_samples = 0, compare_target = 0, augment_target = 0;
  Result<ConfigNode> compare = root->Section("compare"), augment = root->Section("augment");
  ASSERT_TRUE(compare.ok() && augment.ok());
  ASSERT_TRUE(compare->Read("samples", &compare_samples).ok());
  ASSERT_TRUE(augment->Read("samples", &augment_samples).ok());
  ASSERT_TRUE(compare->Read("target", &compare_target).ok());
  ASSERT_TRUE(augment->Read("target", &augment_target).ok());
  EXPECT_EQ(compare_samples, 50);
  EXPECT_EQ(augment_samples, AugmentOptions{}.samples);
  EXPECT_EQ(compare_target, 9);
  EXPECT_EQ(augment_target, 9);
}

TEST(CliCompare, BadArgumentsAreRejected) {
  const std::string dir = test::TempDir();
  WriteSplit(dir);
  const std::string base =
      "compare --data " + dir + "/landmarks --holdout " + dir + "/holdout --out " + dir + "/c";
  auto r = RunGlass("compare --data " + dir + "/landmarks --out " + dir + "/c");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("missing --holdout"), std::string::npos) << r.output;
  r = RunGlass(base + " --methods vanilla,nope");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("'nope' is not one of"), std::string::npos) << r.output;
  r = RunGlass("compare --out " + dir + "/c --resume --target 5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("only --out may be given"), std::string::npos) << r.output;
  r = RunGlass("compare --out " + dir + "/nothing --resume");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("holds no glass compare"), std::string::npos) << r.output;
  r = RunGlass("compare --data " + dir + "/landmarks --holdout " + dir + "/nowhere --out " + dir +
               "/c");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("nowhere"), std::string::npos) << r.output;
  r = RunGlass("compare --tables");
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(dir + "/c"));
}

}  // namespace
}  // namespace glass
