// The run folder's typed files: manifest and attempt rows round-trip exactly, every malformed
// field is a parse error that names file, line and column, the state's phase is an enum, and a
// torn last line is dropped.
#include <gtest/gtest.h>

#include <cmath>

#include "augment/run_folder.h"
#include "io/atomic_file.h"
#include "test_util.h"

namespace glass {
namespace {

ManifestRow Generated() {
  ManifestRow r;
  r.id = 7;
  r.file = RunFolder::ShapeFile(7);
  r.parent = 2;
  r.root = 1;
  r.round = 3;
  r.outcome = ShapeOutcome::kAlreadyFeasible;
  r.energy_before = 1.0 / 3.0;
  r.energy_after = 1e-300;
  r.alpha = 0.1;
  r.predicted_energy = -0.0;
  r.eigenvalues = Eigen::Vector2d(1e-7, 2.5);
  r.code = Eigen::Vector3d(-1.25, std::nextafter(1.0, 2.0), 3e10);
  return r;
}

TEST(RunFolder, ManifestRowsRoundTripBitForBit) {
  const ManifestRow r = Generated();
  const std::string line = FormatManifestRow(r, 2);
  EXPECT_NE(line.find(",already_feasible,"), std::string::npos) << line;
  Result<ManifestRow> back = ParseManifestRow(line, 2, 3, "m");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->id, 7);
  EXPECT_EQ(back->file, "shapes/000007.obj");
  EXPECT_EQ(back->parent, 2);
  EXPECT_EQ(back->root, 1);
  EXPECT_EQ(back->round, 3);
  EXPECT_EQ(back->outcome, ShapeOutcome::kAlreadyFeasible);
  EXPECT_EQ(back->energy_before, r.energy_before);
  EXPECT_EQ(back->energy_after, r.energy_after);
  EXPECT_EQ(back->eigenvalues, r.eigenvalues);
  EXPECT_EQ(back->code, r.code);
  EXPECT_EQ(FormatManifestRow(*back, 2), line);
}

TEST(RunFolder, LandmarkRowsHaveBlankEigenvalues) {
  ManifestRow r;
  r.id = r.root = 0;
  r.file = RunFolder::ShapeFile(0);
  r.code = Eigen::Vector3d(1, 2, 3);
  const std::string line = FormatManifestRow(r, 2);
  EXPECT_EQ(line, "0,shapes/000000.obj,-1,0,0,landmark,0,0,0,0,,,1,2,3");
  Result<ManifestRow> back = ParseManifestRow(line, 2, 3, "m");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->eigenvalues.size(), 0);
}

TEST(RunFolder, TheOldSpelledOutcomeIsRead) {
  std::string line = FormatManifestRow(Generated(), 2);
  line.replace(line.find("already_feasible"), 16, "already feasible");
  Result<ManifestRow> back = ParseManifestRow(line, 2, 3, "m");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->outcome, ShapeOutcome::kAlreadyFeasible);
}

// Each malformed field: a ParseError naming where and the column, never an exception.
TEST(RunFolder, MalformedManifestFieldsAreParseErrors) {
  const std::string good = FormatManifestRow(Generated(), 2);
  struct Case {
    std::string line, message;
  };
  const std::vector<Case> cases = {
      {"", "1 fields, expected 15"},
      {good + ",1", "16 fields, expected 15"},
      {"x" + good.substr(1), "id = 'x' is not an integer"},
      {good.substr(0, good.find(",2,1,")) + ",2.5,1," + good.substr(good.find(",2,1,") + 5),
       "parent = '2.5' is not an integer"},
      {good.substr(0, good.find(",2,1,")) + ",99999999999,1," + good.substr(good.find(",2,1,") + 5),
       "parent = '99999999999' is not an integer"},
      {good.substr(0, good.find("already")) + "maybe" + good.substr(good.find(",0.3333")),
       "outcome = 'maybe' is not one of landmark"},
      {good.substr(0, good.find("0.1,")) + "1e400," + good.substr(good.find("0.1,") + 4),
       "alpha = '1e400' is not a number"},
      {good.substr(0, good.rfind(',')) + ",", "z_2 = '' is not a number"},
      {good.substr(0, good.find(",2,1,")) + ",8,1," + good.substr(good.find(",2,1,") + 5),
       "ids out of order"},
  };
  for (const Case& c : cases) {
    Result<ManifestRow> r = ParseManifestRow(c.line, 2, 3, "run/manifest.csv: line 9");
    ASSERT_FALSE(r.ok()) << c.line;
    EXPECT_EQ(r.status().code(), StatusCode::kParseError);
    EXPECT_NE(r.status().message().find("run/manifest.csv: line 9: " + c.message),
              std::string::npos)
        << r.status().message();
  }
}

TEST(RunFolder, AttemptRowsRoundTripAndRejectBadFields) {
  AttemptRow a;
  a.round = 2;
  a.seed = 11;
  a.id = -1;
  a.outcome = ShapeOutcome::kRejected;
  a.energy_before = 0.002;
  a.halvings = 4;
  a.timings.projection = 0.125;
  const std::string line = FormatAttemptRow(a);
  Result<AttemptRow> back = ParseAttemptRow(line, "a");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(FormatAttemptRow(*back), line);
  EXPECT_EQ(back->outcome, ShapeOutcome::kRejected);
  EXPECT_EQ(back->timings.projection, 0.125);
  Result<AttemptRow> bad = ParseAttemptRow("2,x" + line.substr(4), "attempts.csv: line 3");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("attempts.csv: line 3: seed = 'x' is not an integer"),
            std::string::npos)
      << bad.status().message();
  EXPECT_FALSE(ParseAttemptRow("0" + line.substr(1), "a").ok());  // round 0 explores nothing
  EXPECT_FALSE(ParseAttemptRow(line + ",", "a").ok());
}

TEST(RunFolder, StateRoundTripsAndAnUnknownPhaseIsAnError) {
  const RunFolder folder(test::TempDir());
  RunState s;
  s.phase = RunPhase::kExplore;
  s.round = 4;
  s.round_start = 80;
  s.reached_target = true;
  ASSERT_TRUE(folder.WriteState(s).ok());
  Result<RunState> back = folder.ReadState();
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->phase, RunPhase::kExplore);
  EXPECT_EQ(back->round, 4);
  EXPECT_EQ(back->round_start, 80);
  EXPECT_TRUE(back->reached_target);
  test::WriteText(
      folder.state(),
      R"({"phase": "sleeping", "round": 1, "round_start": 0, "reached_target": false})");
  Result<RunState> bad = folder.ReadState();
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("'sleeping' is not one of train, explore, final, done"),
            std::string::npos)
      << bad.status().message();
  test::WriteText(folder.state(),
                  R"({"phase": "train", "round": -1, "round_start": 0, "reached_target": false})");
  EXPECT_FALSE(folder.ReadState().ok());
}

TEST(RunFolder, ReadManifestChecksHeaderAndIdsAndDropsATornLastLine) {
  const RunFolder folder(test::TempDir());
  ManifestRow r0;
  r0.file = RunFolder::ShapeFile(0);
  r0.code = Eigen::Vector3d(1, 2, 3);
  ManifestRow r1 = r0;
  r1.id = r1.root = 1;
  r1.file = RunFolder::ShapeFile(1);
  ASSERT_TRUE(folder.WriteManifest({r0, r1}, 2, 3).ok());
  Result<std::string> text = ReadFileToString(folder.manifest());
  test::WriteText(folder.manifest(), *text + "2,shapes/000002.obj,0,0,1,proj");
  Result<std::vector<ManifestRow>> rows = folder.ReadManifest(2, 3);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  EXPECT_EQ(rows->size(), 2u);
  EXPECT_EQ(*ReadFileToString(folder.manifest()), *text);  // the torn line is gone from the file
  EXPECT_FALSE(folder.ReadManifest(2, 4).ok());            // another latent size: foreign header
  ASSERT_TRUE(folder.WriteManifest({r1}, 2, 3).ok());      // shape 1 where shape 0 belongs
  Result<std::vector<ManifestRow>> gap = folder.ReadManifest(2, 3);
  ASSERT_FALSE(gap.ok());
  EXPECT_NE(gap.status().message().find("line 2 is not shape 0"), std::string::npos)
      << gap.status().message();
}

TEST(RunFolder, LandmarkSourcesAreReadInIdOrder) {
  const RunFolder folder(test::TempDir());
  test::WriteText(folder.landmarks(), "# landmark id, source file\n0 a b.obj\n1 c.obj\n");
  Result<std::vector<std::string>> s = folder.ReadLandmarkSources();
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(*s, (std::vector<std::string>{"a b.obj", "c.obj"}));
  test::WriteText(folder.landmarks(), "0 a.obj\n2 c.obj\n");
  EXPECT_FALSE(folder.ReadLandmarkSources().ok());
}

TEST(RunFolder, PathsFollowTheLayout) {
  const RunFolder f("runs/a/");
  EXPECT_EQ(f.dir(), "runs/a");
  EXPECT_EQ(f.shape(42), "runs/a/shapes/000042.obj");
  EXPECT_EQ(f.checkpoint(3), "runs/a/checkpoints/round_03.vae");
  EXPECT_EQ(f.shape_highres(1), "runs/a/shapes-highres/000001.obj");
  EXPECT_EQ(f.manifest(), "runs/a/manifest.csv");
}

}  // namespace
}  // namespace glass
