// glass compare as a library: every method on a tiny bent-tube split, the tables, an interrupted
// compare resumed to the same result, and one test per bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "compare/compare.h"
#include "io/atomic_file.h"
#include "test_util.h"

namespace glass {
namespace {

namespace fs = std::filesystem;

Dataset Tubes(const std::vector<double>& angles) {
  Dataset d;
  d.poses = test::BentTubePoses(angles, 10, 8, &d.F);
  for (size_t i = 0; i < angles.size(); ++i) d.files.push_back("tube" + std::to_string(i));
  return d;
}

// Seconds-scale settings: a small VAE, short trainings, two rounds, short chains.
struct Tiny {
  RunConfig config;
  HmcOptions hmc;
  CompareOptions options;
  Tiny() {
    config.vae.latent_dim = 4;
    config.vae.encoder_hidden = {32};
    config.vae.decoder_hidden = {32, 64};
    config.train.threads = 1;
    config.augment.first_epochs = 40;
    config.augment.max_round_steps = 20;
    config.augment.max_rounds = 2;
    config.augment.target = 9;
    config.augment.threads = 1;
    hmc.chains = 2;
    hmc.burn_in = 3;
    hmc.leapfrog_steps = 2;
    options.augmented_steps = 30;
    options.samples = 12;
    options.threads = 1;
  }
};

const Dataset& Landmarks() {
  static const Dataset d = Tubes({0.0, 0.5, 1.0});
  return d;
}
const Dataset& Holdout() {
  static const Dataset d = Tubes({0.25, 0.75});
  return d;
}

Status Create(const std::string& out, const Tiny& t, bool force = false) {
  return CreateCompare(out, Landmarks(), "tubes", Holdout(), "held", t.config, t.hmc, t.options,
                       force);
}

std::string Read(const std::string& path) {
  Result<std::string> s = ReadFileToString(path);
  return s.ok() ? *s : "";
}

// One full compare, made once and shared by the tests that read it.
const std::string& Full() {
  static const std::string out = [] {
    const std::string dir = test::TempDir() + "/full";
    EXPECT_TRUE(Create(dir, Tiny()).ok());
    Result<CompareSummary> s = RunCompare(dir, {});
    EXPECT_TRUE(s.ok()) << s.status().message();
    return dir;
  }();
  return out;
}

TEST(Compare, RunsEveryMethodAndWritesItsMetrics) {
  const std::string& out = Full();
  for (const auto& [name, m] : CompareMethodNames()) {
    Result<ConfigNode> j = ConfigNode::ReadFile(out + "/methods/" + name + "/metrics.json");
    ASSERT_TRUE(j.ok()) << name << ": " << j.status().message();
    double coverage = -1, smooth = -1;
    int generated = 0, pairs = 0;
    ASSERT_TRUE(j->Read("coverage", &coverage).ok());
    ASSERT_TRUE(j->Read("generation_smoothness", &smooth).ok());
    ASSERT_TRUE(j->Read("generated_count", &generated).ok());
    ASSERT_TRUE(j->Read("interpolation_pairs", &pairs).ok());
    EXPECT_LT(coverage, 1.0) << name;
    EXPECT_GT(smooth, 0.0) << name;
    const bool augments = name == std::string("glass") || name == std::string("perturb") ||
                          name == std::string("deform-perturb") ||
                          name == std::string("perturb-project");
    // Every method reports the landmarks' own coverage (the control row) and its novelty.
    double landmarks_coverage = -1, spacing = -1;
    int copies = -1;
    ASSERT_TRUE(j->Read("landmarks_coverage", &landmarks_coverage).ok());
    ASSERT_TRUE(j->Read("landmark_spacing", &spacing).ok());
    ASSERT_TRUE(j->Read("novelty_copies", &copies).ok());
    EXPECT_GT(landmarks_coverage, 0.0) << name;
    EXPECT_GT(spacing, 0.0) << name;
    if (name == std::string("holdout")) {  // the truth itself: nothing to find, its own surfaces
      EXPECT_EQ(generated, 2);
      EXPECT_EQ(coverage, 0.0);
      EXPECT_NEAR(smooth, MeanMeshSmoothness(Holdout().poses, Holdout().F), 1e-6 * smooth);
      EXPECT_EQ(copies, 0);  // no holdout pose is a landmark
      EXPECT_FALSE(fs::exists(out + "/methods/holdout/model.vae"));
      EXPECT_EQ(pairs, 0);
      continue;
    }
    EXPECT_GT(coverage, 0.0) << name;
    if (name == std::string("landmarks")) {
      EXPECT_EQ(generated, 3);
      EXPECT_EQ(coverage, landmarks_coverage);
      EXPECT_EQ(copies, 3);  // every shape is a landmark
      EXPECT_FALSE(fs::exists(out + "/methods/landmarks/model.vae"));
      EXPECT_EQ(pairs, 0);
      continue;
    }
    if (augments) {
      EXPECT_EQ(copies, 3) << name;  // the augmented set starts with the landmarks
      // The augmented set itself: landmarks plus what two rounds added, at most the target.
      EXPECT_GT(generated, 3) << name;
      EXPECT_LE(generated, 9) << name;
      EXPECT_TRUE(fs::exists(out + "/methods/" + name + "/run/model.vae")) << name;
    } else {
      EXPECT_EQ(generated, 12) << name;  // compare.samples decodes (or HMC codes)
      EXPECT_TRUE(fs::exists(out + "/methods/" + name + "/model.vae")) << name;
    }
    // Three landmark pairs, except Deep-MCMC (its model is the vanilla VAE; the paper omits it).
    EXPECT_EQ(pairs, name == std::string("deep-mcmc") ? 0 : 3) << name;
  }
}

TEST(Compare, TablesAreNormalisedToVanillaInThePapersLayout) {
  const std::string md = Read(Full() + "/tables.md");
  for (const char* h :
       {"Vanilla VAE", "Landmarks", "Holdout", "+Interpolation", "+Interp. +Energy", "LIMP-ARAP",
        "Deep-MCMC", "+ARAP SI", "GLASS", "(2) +L_deform", "(5) (3)+project"})
    EXPECT_NE(md.find(h), std::string::npos) << h;
  // Vanilla's own cells are exactly 1 in every table.
  EXPECT_NE(md.find("| tubes | 1.00 / 1.00 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| tubes | 1.00 / 1.00 / 1.00 |"), std::string::npos) << md;
  const std::string csv = Read(Full() + "/metrics.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 14);  // header + 13 methods
  EXPECT_NE(csv.find("\nvanilla,12,"), std::string::npos);
  // The ratio columns of vanilla are 1.
  const size_t v = csv.find("\nvanilla,");
  const std::string line = csv.substr(v + 1, csv.find('\n', v + 1) - v - 1);
  EXPECT_NE(line.find(",1,1,1,1,1,1,1,1"), std::string::npos) << line;
  // Tables over several folders: one row per compare.
  Result<std::string> two = CompareTables({Full(), Full()});
  ASSERT_TRUE(two.ok());
  size_t rows = 0;
  for (size_t p = 0; (p = two->find("| tubes | 1.00 / 1.00 |", p)) != std::string::npos; ++p)
    ++rows;
  EXPECT_EQ(rows, 4u);  // two rows in each of the two generation-type tables
}

TEST(Compare, RigidAlignmentScoresEveryCoverageAlignedAndLabelsTheSplit) {
  const std::string dir = test::TempDir() + "/rigid";
  Tiny t;
  t.options.methods = "landmarks,vanilla";
  t.options.alignment = Alignment::kRigid;
  ASSERT_TRUE(Create(dir, t).ok());
  Result<CompareSummary> s = RunCompare(dir, {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  Result<ConfigNode> m = ConfigNode::ReadFile(dir + "/methods/landmarks/metrics.json");
  ASSERT_TRUE(m.ok()) << m.status().message();
  std::string alignment;
  double coverage = -1;
  ASSERT_TRUE(m->Read("alignment", &alignment).ok() && m->Read("coverage", &coverage).ok());
  EXPECT_EQ(alignment, "rigid");
  Result<CoverageResult> rigid = Coverage(Holdout().poses, Landmarks().poses, 1, Alignment::kRigid);
  Result<CoverageResult> raw = Coverage(Holdout().poses, Landmarks().poses, 1);
  ASSERT_TRUE(rigid.ok() && raw.ok());
  EXPECT_DOUBLE_EQ(coverage, rigid->coverage);
  EXPECT_GT(std::abs(rigid->coverage - raw->coverage), 1e-6);  // the alignment mattered
  const std::string md = Read(dir + "/tables.md");
  EXPECT_NE(md.find("| tubes (rigidly aligned) | 1.00 / 1.00 |"), std::string::npos) << md;
  EXPECT_EQ(Read(Full() + "/tables.md").find("rigidly aligned"), std::string::npos);
}

TEST(Compare, AreaSmoothnessScaleScoresEverySmoothnessAtUnitAreaAndLabelsTheSplit) {
  const std::string dir = test::TempDir() + "/area";
  Tiny t;
  t.options.methods = "landmarks,holdout";
  t.options.smoothness_scale = SmoothnessScale::kArea;
  ASSERT_TRUE(Create(dir, t).ok());
  Result<CompareSummary> s = RunCompare(dir, {});
  ASSERT_TRUE(s.ok()) << s.status().message();
  for (const auto& [name, set] : {std::pair<std::string, const Dataset*>{"landmarks", &Landmarks()},
                                  {"holdout", &Holdout()}}) {
    Result<ConfigNode> m = ConfigNode::ReadFile(dir + "/methods/" + name + "/metrics.json");
    ASSERT_TRUE(m.ok()) << m.status().message();
    std::string scale;
    double smooth = -1;
    ASSERT_TRUE(m->Read("smoothness_scale", &scale).ok() &&
                m->Read("generation_smoothness", &smooth).ok());
    EXPECT_EQ(scale, "area");
    const double area = MeanMeshSmoothness(set->poses, set->F, SmoothnessScale::kArea);
    EXPECT_NEAR(smooth, area, 1e-6 * area) << name;
    // The control: the paper's scale gives another value on these tubes.
    EXPECT_GT(std::abs(MeanMeshSmoothness(set->poses, set->F) / area - 1.0), 0.01) << name;
  }
  const std::string md = Read(dir + "/tables.md");
  EXPECT_NE(md.find("| tubes (smoothness at unit area) |"), std::string::npos) << md;
  EXPECT_EQ(Read(Full() + "/tables.md").find("unit area"), std::string::npos);
}

TEST(Compare, InterruptedAndResumedEqualsUninterrupted) {
  const std::string out = test::TempDir() + "/resumed";
  Tiny t;
  t.options.methods = "vanilla,interp,glass";
  ASSERT_TRUE(Create(out, t).ok());
  std::atomic<bool> stop{false};
  CompareCallbacks cb;
  cb.stop = &stop;
  int messages = 0;
  // Stop inside GLASS's run, after some of its progress lines.
  cb.on_message = [&](const std::string& line) {
    if (line.find("round 1") != std::string::npos && ++messages == 2) stop = true;
  };
  Result<CompareSummary> first = RunCompare(out, cb);
  ASSERT_TRUE(first.ok()) << first.status().message();
  EXPECT_TRUE(first->interrupted);
  EXPECT_EQ(first->done, 2);
  EXPECT_FALSE(fs::exists(out + "/methods/glass/metrics.json"));
  const std::string vanilla = Read(out + "/methods/vanilla/metrics.json");
  Result<CompareSummary> second = RunCompare(out, {});
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_FALSE(second->interrupted);
  EXPECT_EQ(second->done, 3);
  EXPECT_EQ(Read(out + "/methods/vanilla/metrics.json"), vanilla);  // not redone
  // The same three methods, uninterrupted, in the full compare: the same metrics.
  for (const char* m : {"vanilla", "interp", "glass"}) {
    ConfigNode a = *ConfigNode::ReadFile(out + "/methods/" + m + "/metrics.json");
    ConfigNode b = *ConfigNode::ReadFile(Full() + "/methods/" + m + "/metrics.json");
    for (const char* key : {"coverage", "generation_smoothness", "interpolation_arap"}) {
      double x = 0, y = 1;
      ASSERT_TRUE(a.Read(key, &x).ok());
      ASSERT_TRUE(b.Read(key, &y).ok());
      EXPECT_EQ(x, y) << m << " " << key;
    }
  }
}

TEST(CompareBadInput, TooFewLandmarks) {
  Tiny t;
  const Status s = CreateCompare(test::TempDir() + "/one", Tubes({0.0}), "one", Holdout(), "held",
                                 t.config, t.hmc, t.options, false);
  EXPECT_NE(s.message().find("at least two landmarks"), std::string::npos) << s.message();
}

TEST(CompareBadInput, HoldoutOfAnotherMesh) {
  Tiny t;
  Dataset other;
  other.poses = test::BentTubePoses({0.3}, 9, 8, &other.F);
  const Status s = CreateCompare(test::TempDir() + "/other", Landmarks(), "tubes", other, "other",
                                 t.config, t.hmc, t.options, false);
  EXPECT_NE(s.message().find("not one mesh"), std::string::npos) << s.message();
  EXPECT_FALSE(fs::exists(test::TempDir() + "/other"));
}

TEST(CompareBadInput, TargetNotAboveTheLandmarks) {
  Tiny t;
  t.options.target = 3;
  const Status s = Create(test::TempDir() + "/target", t);
  EXPECT_NE(s.message().find("must exceed the landmark count"), std::string::npos) << s.message();
}

// The models' samples are decoded in memory: a count that cannot fit is refused up front.
TEST(CompareBadInput, SamplesThatCannotFitInMemory) {
  Tiny t;
  t.options.samples = 2000000000;
  const std::string out = test::TempDir() + "/samples";
  const Status s = Create(out, t);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("compare.samples = 2000000000: 2000000000 shapes of"),
            std::string::npos)
      << s.message();
  EXPECT_FALSE(fs::exists(out));
}

TEST(CompareBadInput, UnknownMethodAndBadOptions) {
  Tiny t;
  t.options.methods = "vanilla,glas";
  EXPECT_NE(Create(test::TempDir() + "/m", t).message().find("'glas' is not one of"),
            std::string::npos);
  Tiny u;
  u.options.augmented_steps = 0;
  EXPECT_NE(Create(test::TempDir() + "/m", u).message().find("augmented_steps"), std::string::npos);
  Tiny h;
  h.hmc.temperature = 0;
  EXPECT_NE(Create(test::TempDir() + "/m", h).message().find("temperature"), std::string::npos);
  EXPECT_FALSE(fs::exists(test::TempDir() + "/m"));
}

TEST(CompareBadInput, ForeignFolderIsNeverTouchedAndACompareNeedsForce) {
  const std::string dir = test::TempDir() + "/foreign";
  fs::create_directories(dir);
  test::WriteText(dir + "/precious.txt", "keep me");
  const Status s = Create(dir, Tiny(), true);
  EXPECT_NE(s.message().find("not a glass compare folder"), std::string::npos) << s.message();
  EXPECT_EQ(Read(dir + "/precious.txt"), "keep me");
  const std::string again = test::TempDir() + "/again";
  Tiny t;
  t.options.methods = "vanilla";
  ASSERT_TRUE(Create(again, t).ok());
  EXPECT_NE(Create(again, t).message().find("--resume"), std::string::npos);
  EXPECT_TRUE(Create(again, t, true).ok());
  EXPECT_FALSE(RunCompare(dir, {}).ok());  // not a compare
}

}  // namespace
}  // namespace glass
