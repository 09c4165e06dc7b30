// mpirun glass augment / compare (issue 18) as a user runs them: the folder of 2 and 3 ranks is
// the single process's byte for byte; a rank killed or hung mid-run stops the job with a message
// and --resume (with another rank count) reaches the same files; compare's methods over ranks
// give the single process's metrics; one-process commands refuse several ranks.
// Built when CMake found MPI and its launcher (MPIEXEC); CI runs as root, hence the
// OMPI_ALLOW_RUN_AS_ROOT variables Open MPI documents.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <sstream>

#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "shapes/tentacle.h"
#include "test_util.h"

namespace glass {
namespace {

namespace fs = std::filesystem;
using test::CliRun;
using test::RunGlass;
using test::RunShell;

const char* kTiny = R"({
  "vae": {"latent_dim": 8, "encoder_hidden": [64], "decoder_hidden": [64, 128]},
  "train": {"epochs": 20, "batch_size": 8, "patience": 0, "micro_batches": 3},
  "augment": {"target": 14, "first_epochs": 150, "max_round_steps": 40, "threads": 1, "seed": 3}
})";

std::string Mpirun(int ranks) {
  return "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " + std::string(GLASS_MPIEXEC) +
         " --oversubscribe -np " + std::to_string(ranks) + " " + GLASS_BINARY;
}
CliRun RunMpi(int ranks, const std::string& args) { return RunShell(Mpirun(ranks) + " " + args); }

using Fixture = test::TentacleFixture;
Fixture Make() { return test::MakeTentacleFixture(kTiny); }

std::string Read(const std::string& path) {
  Result<std::string> s = ReadFileToString(path);
  return s.ok() ? *s : "<unreadable " + path + ">";
}

// attempts.csv without its timing columns (the only run-to-run difference).
std::string AttemptsWithoutTimes(const std::string& path) {
  std::stringstream in(Read(path)), out;
  for (std::string line; std::getline(in, line);) {
    std::stringstream ls(line);
    std::string f;
    for (int i = 0; i < 10 && std::getline(ls, f, ','); ++i) out << f << ",";
    out << "\n";
  }
  return out.str();
}

// Every file of two run folders is equal (the same names, the same bytes), but log.txt (times)
// and attempts.csv's timing columns.
void ExpectSameFolder(const std::string& a, const std::string& b, const std::string& what) {
  std::set<std::string> fa, fb;
  for (const auto& e : fs::recursive_directory_iterator(a))
    if (e.is_regular_file()) fa.insert(fs::relative(e.path(), a).string());
  for (const auto& e : fs::recursive_directory_iterator(b))
    if (e.is_regular_file()) fb.insert(fs::relative(e.path(), b).string());
  EXPECT_EQ(fa, fb) << what;
  EXPECT_TRUE(fa.count("model.vae")) << what;
  for (const std::string& f : fa) {
    if (f == "log.txt" || f.rfind(".lock") != std::string::npos) continue;
    if (f == "attempts.csv")
      EXPECT_EQ(AttemptsWithoutTimes(a + "/" + f), AttemptsWithoutTimes(b + "/" + f)) << what;
    else
      EXPECT_TRUE(Read(a + "/" + f) == Read(b + "/" + f)) << what << ": " << f << " differs";
  }
}

// Starts `glass augment` under mpirun in the background, waits until the manifest lists 9 shapes
// (the landmarks and a few new ones: mid-exploration), sends `signal` to rank `rank`, and
// returns mpirun's exit code and output.
CliRun FaultAt(int ranks, int rank, const std::string& signal, const std::string& args,
               const std::string& out) {
  const std::string log = out + ".log";
  const std::string script =
      "( " + Mpirun(ranks) + " " + args + " > " + log + " 2>&1 & mp=$!; " +
      "for i in $(seq 1 2400); do n=$(cat " + out +
      "/manifest.csv 2>/dev/null | wc -l); [ \"$n\" -ge 9 ] && break; sleep 0.025; done; " +
      "for p in $(pgrep -P $mp); do tr '\\0' '\\n' < /proc/$p/environ | grep -qx "
      "OMPI_COMM_WORLD_RANK=" +
      std::to_string(rank) + " && kill -" + signal + " $p; done; wait $mp; echo \"exit $?\" )";
  CliRun r = RunShell(script);
  r.output += Read(log);
  return r;
}

TEST(MpiAugment, TwoAndThreeRanksWriteTheOneProcessFolderByteForByte) {
  const Fixture s = Make();
  const std::string args = "augment --data " + s.data + " --config " + s.config + " --out ";
  const CliRun one = RunGlass(args + s.dir + "/one");
  ASSERT_EQ(one.code, 0) << one.output;
  for (int ranks : {2, 3}) {
    const std::string out = s.dir + "/np" + std::to_string(ranks);
    const CliRun r = RunMpi(ranks, args + out);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find(std::to_string(ranks) + " ranks x 1 threads"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("14 shapes (5 landmarks + 9 generated)"), std::string::npos);
    ExpectSameFolder(s.dir + "/one", out, std::to_string(ranks) + " ranks");
  }
}

TEST(MpiAugment, KilledRankResumesWithAnotherRankCountToTheSameFolder) {
  const Fixture s = Make();
  const std::string args = "augment --data " + s.data + " --config " + s.config + " --out ";
  ASSERT_EQ(RunGlass(args + s.dir + "/one").code, 0);
  // A worker killed: the launcher ends the job; resumed on 2 ranks.
  const std::string a = s.dir + "/a";
  CliRun r = FaultAt(3, 1, "9", args + a, a);
  EXPECT_EQ(r.output.find("exit 0"), std::string::npos) << r.output;
  ASSERT_FALSE(fs::exists(a + "/model.vae")) << "the run finished before the kill";
  r = RunMpi(2, "augment --out " + a + " --resume");
  ASSERT_EQ(r.code, 0) << r.output;
  ExpectSameFolder(s.dir + "/one", a, "worker killed, resumed on 2 ranks");
  // Rank 0 killed: resumed in one process.
  const std::string b = s.dir + "/b";
  r = FaultAt(2, 0, "9", args + b, b);
  EXPECT_EQ(r.output.find("exit 0"), std::string::npos) << r.output;
  ASSERT_FALSE(fs::exists(b + "/model.vae"));
  r = RunGlass("augment --out " + b + " --resume");
  ASSERT_EQ(r.code, 0) << r.output;
  ExpectSameFolder(s.dir + "/one", b, "rank 0 killed, resumed in one process");
}

TEST(MpiAugment, AHungRankEndsTheJobWithAMessageAndResumeFinishes) {
  const Fixture s = Make();
  const std::string args = "augment --data " + s.data + " --config " + s.config + " --out ";
  ASSERT_EQ(RunGlass(args + s.dir + "/one").code, 0);
  const std::string a = s.dir + "/a";
  const CliRun r = FaultAt(3, 2, "STOP", args + a + " --mpi-timeout 3", a);
  EXPECT_EQ(r.output.find("exit 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no progress in a collective"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--resume continues"), std::string::npos);
  const CliRun resumed = RunMpi(2, "augment --out " + a + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  ExpectSameFolder(s.dir + "/one", a, "hung rank, resumed on 2 ranks");
}

TEST(MpiAugment, SetupErrorsStopEveryRankWithOneMessage) {
  const Fixture s = Make();
  const CliRun r = RunMpi(2, "augment --out " + s.dir + "/none --resume");
  EXPECT_EQ(r.code, 1) << r.output;
  const std::string msg = "holds no glass augment run to resume";
  const size_t at = r.output.find(msg);
  EXPECT_NE(at, std::string::npos) << r.output;
  EXPECT_EQ(r.output.find(msg, at + 1), std::string::npos) << "printed by every rank: " << r.output;
}

TEST(MpiCompare, MethodsOverTwoRanksGiveTheOneProcessMetrics) {
  const Fixture s = Make();
  const PoseSet set = TentaclePoses(9, 8);
  const std::string holdout = s.dir + "/holdout";
  fs::create_directories(holdout);
  for (size_t p = 0; p < set.poses.size(); ++p)
    ASSERT_TRUE(
        WriteMesh(holdout + "/" + set.names[p] + ".obj", {set.poses[p] * 1.01, set.F}).ok());
  const std::string args = "compare --data " + s.data + " --holdout " + holdout + " --config " +
                           s.config + " --methods landmarks,vanilla,interp --samples 20 " +
                           "--target 10 --epochs 30 --out ";
  const CliRun one = RunGlass(args + s.dir + "/one");
  ASSERT_EQ(one.code, 0) << one.output;
  const CliRun two = RunMpi(2, args + s.dir + "/two");
  ASSERT_EQ(two.code, 0) << two.output;
  EXPECT_NE(two.output.find("rank 1: [2/3] vanilla"), std::string::npos) << two.output;
  EXPECT_TRUE(fs::exists(s.dir + "/two/log-rank-1.txt"));
  for (const char* m : {"landmarks", "vanilla", "interp"}) {
    std::string a = Read(s.dir + "/one/methods/" + std::string(m) + "/metrics.json");
    std::string b = Read(s.dir + "/two/methods/" + std::string(m) + "/metrics.json");
    auto drop_seconds = [](std::string j) {
      const size_t at = j.find("\"seconds\"");
      if (at != std::string::npos) j.erase(at, j.find('\n', at) - at);
      return j;
    };
    EXPECT_EQ(drop_seconds(a), drop_seconds(b)) << m;
  }
  EXPECT_EQ(Read(s.dir + "/two/metrics.csv"), Read(s.dir + "/one/metrics.csv"));
}

TEST(Mpi, OneProcessCommandsRefuseSeveralRanks) {
  const Fixture s = Make();
  const CliRun r =
      RunMpi(2, "energy --rest " + s.data + "/" + TentaclePoses(9, 8).names[0] +
                    ".obj --deformed " + s.data + "/" + TentaclePoses(9, 8).names[1] + ".obj");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("runs in one process"), std::string::npos) << r.output;
  // One rank is a single process.
  const CliRun one = RunMpi(1, "help energy");
  EXPECT_EQ(one.code, 0) << one.output;
}

}  // namespace
}  // namespace glass
