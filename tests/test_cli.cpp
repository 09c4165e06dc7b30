// The glass command line, run as a user would: output format, files written, and exit codes with
// messages that name the file and the problem.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "io/mesh_io.h"
#include "io/text_arrays.h"
#include "resolution/decimate.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "test_util.h"

namespace glass {
namespace {

using test::CliRun;
CliRun Glass(const std::string& args) { return test::RunGlass(args); }

TEST(Cli, EnergyPrintsExactValues) {
  const std::string dir = test::TempDir();
  const Mesh m = CubeSphereMesh(4);
  const Mesh d{test::Perturb(m.V, 0.03, 1), m.F};
  ASSERT_TRUE(WriteMesh(dir + "/rest.obj", m).ok());
  ASSERT_TRUE(WriteMesh(dir + "/def.ply", d).ok());
  for (const std::string w : {"cotan", "uniform", "mean-value", "cotan-raw"}) {
    const CliRun r = Glass("energy " + dir + "/rest.obj " + dir + "/def.ply --weights " + w);
    ASSERT_EQ(r.code, 0) << r.output;
    std::istringstream in(r.output);
    std::string k1, k2;
    double e, rel;
    in >> k1 >> e >> k2 >> rel;
    EXPECT_EQ(k1, "energy");
    EXPECT_EQ(k2, "relative");
    const ArapEnergy E(m.V, m.F, *WeightTypeFromName(w));
    EXPECT_EQ(e, E.Value(d.V)) << w;  // %.17g round-trips
    EXPECT_EQ(rel, E.Value(d.V) / E.rest_norm()) << w;
  }
}

// DEFORMED may list each face from another corner (one triangulation); a different triangle is
// an error naming the face.
TEST(Cli, EnergyAcceptsFacesStartingAtAnotherCorner) {
  const std::string dir = test::TempDir();
  const Mesh m = CubeSphereMesh(4);
  Mesh d{test::Perturb(m.V, 0.03, 1), m.F};
  ASSERT_TRUE(WriteMesh(dir + "/rest.obj", m).ok());
  ASSERT_TRUE(WriteMesh(dir + "/def.obj", d).ok());
  for (Eigen::Index f = 0; f < d.F.rows(); ++f) d.F.row(f) << m.F(f, 1), m.F(f, 2), m.F(f, 0);
  ASSERT_TRUE(WriteMesh(dir + "/def-rotated.obj", d).ok());
  const CliRun plain = Glass("energy " + dir + "/rest.obj " + dir + "/def.obj");
  const CliRun rotated = Glass("energy " + dir + "/rest.obj " + dir + "/def-rotated.obj");
  ASSERT_EQ(rotated.code, 0) << rotated.output;
  EXPECT_EQ(rotated.output, plain.output);
  d.F(5, 0) = m.F(6, 0) == m.F(5, 1) ? m.F(6, 1) : m.F(6, 0);
  ASSERT_TRUE(WriteMesh(dir + "/def-other.obj", d).ok());
  const CliRun other = Glass("energy " + dir + "/rest.obj " + dir + "/def-other.obj");
  EXPECT_EQ(other.code, 1);
  EXPECT_NE(other.output.find("face list differs from " + dir + "/rest.obj at face 5"),
            std::string::npos)
      << other.output;
}

TEST(Cli, EnergyInThePapersConventionPrintsBothUnitsAndTheirRatio) {
  const std::string dir = test::TempDir();
  const Mesh m = CubeSphereMesh(4);
  const Mesh d{test::Perturb(m.V, 0.03, 1), m.F};
  ASSERT_TRUE(WriteMesh(dir + "/rest.obj", m).ok());
  ASSERT_TRUE(WriteMesh(dir + "/def.obj", d).ok());
  const CliRun r = Glass("energy " + dir + "/rest.obj " + dir + "/def.obj --convention paper");
  ASSERT_EQ(r.code, 0) << r.output;
  std::istringstream in(r.output);
  std::string k1, k2, k3, k4, k5;
  double paper, rel, ratio, uniform;
  in >> k1 >> paper >> k2 >> rel >> k3 >> ratio >> k4 >> k5 >> uniform;
  EXPECT_EQ(k1 + k2 + k3 + k4 + k5, "paperrelativeratiouniform-strainratio") << r.output;
  double expected_rel = 0;
  ArapEnergyValue(m.V, m.F, d.V, &expected_rel);
  EXPECT_EQ(paper, PaperArapEnergy(m.V, m.F, d.V));
  EXPECT_EQ(rel, expected_rel);
  EXPECT_DOUBLE_EQ(ratio, rel / paper);
  EXPECT_DOUBLE_EQ(uniform, 1.0 / PaperEnergyScale(m.V, m.F));
  const CliRun bad = Glass("energy " + dir + "/rest.obj " + dir + "/def.obj --convention authors");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("authors"), std::string::npos) << bad.output;
}

// Writes DIR/tube.off (m, a 12×10 tube) and the handle files of a sideways pull: ring 0 fixed
// (fixed.txt), ring 11 (moved.txt) to its positions + (1, 0, −0.5) (to.txt, also returned).
void WriteTubeHandles(const std::string& dir, const Mesh& m, MatrixX3d* to) {
  ASSERT_TRUE(WriteMesh(dir + "/tube.off", m).ok());
  std::string fixed, moved;
  to->resize(10, 3);
  for (int j = 0; j < 10; ++j) {
    fixed += std::to_string(j) + "\n";
    moved += std::to_string(110 + j) + " ";
    to->row(j) = m.V.row(110 + j) + Eigen::RowVector3d(1.0, 0.0, -0.5);
  }
  test::WriteText(dir + "/fixed.txt", fixed);
  test::WriteText(dir + "/moved.txt", moved);
  ASSERT_TRUE(WritePositionFile(dir + "/to.txt", *to).ok());
}

TEST(Cli, DeformMovesHandlesAndWritesTheResult) {
  const std::string dir = test::TempDir();
  const Mesh m = TubeMesh(12, 10, 1.0, 4.0);
  MatrixX3d to;
  WriteTubeHandles(dir, m, &to);
  for (const std::string solver : {"newton", "local-global"}) {
    const std::string out = dir + "/out-" + solver + ".obj";
    const CliRun r =
        Glass("deform --mesh " + dir + "/tube.off --fixed " + dir + "/fixed.txt --moved " + dir +
              "/moved.txt --to " + dir + "/to.txt --out " + out + " --solver " + solver);
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("iterations"), std::string::npos);
    Result<Mesh> res = ReadMesh(out);
    ASSERT_TRUE(res.ok()) << res.status().message();
    for (int j = 0; j < 10; ++j) {
      EXPECT_EQ(res->V.row(j), m.V.row(j));
      EXPECT_EQ(res->V.row(110 + j), to.row(j));
    }
    EXPECT_GT(ArapEnergy(m.V, m.F).Value(res->V), 0.0);
  }
}

// Two poses of a sphere: rest and a smooth bulge (relative energy ~1e-4).
std::string SphereDataset(Mesh* rest) {
  const std::string dir = test::TempDir();
  *rest = CubeSphereMesh(10);
  MatrixX3d bulge = rest->V;
  for (Eigen::Index i = 0; i < bulge.rows(); ++i)
    bulge.row(i) *= 1.0 + 0.01 * std::sin(3 * bulge(i, 0));
  EXPECT_TRUE(WriteMesh(dir + "/1.obj", *rest).ok());
  EXPECT_TRUE(WriteMesh(dir + "/2.obj", Mesh{bulge, rest->F}).ok());
  return dir;
}

TEST(Cli, DecimateThenTransferRoundTrip) {
  Mesh rest;
  const std::string data = SphereDataset(&rest), out = test::TempDir();
  CliRun r = Glass("decimate --data " + data + " --vertices 200 --out " + out + "/low");
  ASSERT_EQ(r.code, 0) << r.output;
  Result<std::vector<int>> map = ReadIndexMap(out + "/low/map.txt");
  ASSERT_TRUE(map.ok());
  ASSERT_EQ(map->size(), 200u);
  Result<Mesh> low2 = ReadMesh(out + "/low/2.obj");
  ASSERT_TRUE(low2.ok());
  ASSERT_EQ(low2->V.rows(), 200);
  r = Glass("transfer --rest " + data + "/1.obj --map " + out + "/low/map.txt --input " + out +
            "/low --out " + out + "/high");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("[2/2]"), std::string::npos) << r.output;
  Result<Mesh> high2 = ReadMesh(out + "/high/2.obj");
  Result<Mesh> orig2 = ReadMesh(data + "/2.obj");
  ASSERT_TRUE(high2.ok() && orig2.ok());
  EXPECT_EQ(high2->F, rest.F);
  for (size_t k = 0; k < map->size(); ++k)
    EXPECT_EQ(high2->V.row((*map)[k]), orig2->V.row((*map)[k]));
  EXPECT_LT((high2->V - orig2->V).rowwise().norm().mean(), 2e-3);
}

TEST(Cli, ProjectFileAndFolder) {
  Mesh rest;
  const std::string data = SphereDataset(&rest), out = test::TempDir();
  CliRun r =
      Glass("project --rest " + data + "/1.obj --input " + data + "/2.obj --out " + out + "/p.obj");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("projected"), std::string::npos) << r.output;
  Result<Mesh> p = ReadMesh(out + "/p.obj");
  ASSERT_TRUE(p.ok());
  EXPECT_LE(ArapEnergy(rest.V, rest.F).RelativeValue(p->V), 1e-5);
  r = Glass("project --rest " + data + "/1.obj --input " + data + " --out " + out +
            "/all --solver newton");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("already feasible 1"), std::string::npos) << r.output;
  EXPECT_TRUE(ReadMesh(out + "/all/1.obj").ok());
  EXPECT_TRUE(ReadMesh(out + "/all/2.obj").ok());
}

TEST(Cli, ProjectFolderPairedByName) {
  Mesh rest;
  const std::string seeds = SphereDataset(&rest), cands = test::TempDir(), out = test::TempDir();
  // Candidates a.obj, b.obj: bulges of seeds a.obj (= rest) and b.obj (= the first bulge).
  Result<Mesh> b = ReadMesh(seeds + "/2.obj");
  ASSERT_TRUE(b.ok());
  std::filesystem::rename(seeds + "/1.obj", seeds + "/a.obj");
  std::filesystem::rename(seeds + "/2.obj", seeds + "/b.obj");
  for (const auto& [name, base] : {std::pair<std::string, MatrixX3d>{"a", rest.V}, {"b", b->V}}) {
    MatrixX3d c = base;
    for (Eigen::Index i = 0; i < c.rows(); ++i) c.row(i) *= 1.0 + 0.01 * std::cos(4 * c(i, 1));
    ASSERT_TRUE(WriteMesh(cands + "/" + name + ".obj", Mesh{c, rest.F}).ok());
  }
  const CliRun r = Glass("project --rest " + seeds + " --input " + cands + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("[2/2]"), std::string::npos);
  Result<Mesh> pb = ReadMesh(out + "/b.obj");
  ASSERT_TRUE(pb.ok());
  // Paired with seed b, not a: its energy w.r.t. b is at the tolerance.
  EXPECT_LE(ArapEnergy(b->V, rest.F).RelativeValue(pb->V), 1e-5);
  EXPECT_GT(ArapEnergy(b->V, rest.F).RelativeValue(pb->V), 0.99e-5);
}

// A candidate without a rest of its name fails before any candidate is projected or written.
TEST(CliBadInput, ProjectFolderWithAnUnpairedCandidateWritesNothing) {
  Mesh rest;
  const std::string seeds = SphereDataset(&rest), cands = test::TempDir(),
                    out = test::TempDir() + "/out";
  for (const char* name : {"1", "zz"})  // 1.obj has a rest of its name in seeds, zz.obj none
    ASSERT_TRUE(WriteMesh(cands + "/" + name + ".obj", rest).ok());
  const CliRun r = Glass("project --rest " + seeds + " --input " + cands + " --out " + out);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("zz.obj: no rest mesh named zz.* in " + seeds), std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("[1/2]"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(CliBadInput, ProjectRejectsAHighEnergyCandidate) {
  Mesh rest;
  const std::string data = SphereDataset(&rest), out = test::TempDir();
  const CliRun r = Glass("project --rest " + data + "/1.obj --input " + data + "/2.obj --out " +
                         out + "/p.obj --reject 1.5e-5");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("rejected"), std::string::npos) << r.output;
  // It says why, and what to do.
  EXPECT_NE(r.output.find("is above --reject 1.5e-05; give a larger --reject"), std::string::npos)
      << r.output;
  EXPECT_FALSE(std::ifstream(out + "/p.obj").good());
}

TEST(CliBadInput, DecimateTargetTooLarge) {
  Mesh rest;
  const std::string data = SphereDataset(&rest);
  const CliRun r = Glass("decimate --data " + data + " --vertices 100000 --out " + test::TempDir());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("1.obj"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not below"), std::string::npos) << r.output;
}

TEST(CliBadInput, TransferMapDoesNotMatchInput) {
  Mesh rest;
  const std::string data = SphereDataset(&rest), dir = test::TempDir();
  test::WriteText(dir + "/map.txt", "0\n1\n2\n");
  const CliRun r = Glass("transfer --rest " + data + "/1.obj --map " + dir + "/map.txt --input " +
                         data + "/2.obj --out " + dir + "/o");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("map.txt"), std::string::npos) << r.output;
}

TEST(CliBadInput, MissingMeshFileIsNamed) {
  const CliRun r = Glass("energy /nonexistent/rest.obj /nonexistent/def.obj");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("/nonexistent/rest.obj"), std::string::npos) << r.output;
}

TEST(CliBadInput, VertexCountDiffers) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/a.obj", GridMesh(2, 2)).ok());
  ASSERT_TRUE(WriteMesh(dir + "/b.obj", GridMesh(3, 2)).ok());
  const CliRun r = Glass("energy " + dir + "/a.obj " + dir + "/b.obj");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("b.obj"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vertex count differs"), std::string::npos) << r.output;
}

TEST(CliBadInput, UnknownOptionAndCommand) {
  CliRun r = Glass("energy a.obj b.obj --weigths cotan");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--weigths"), std::string::npos) << r.output;
  r = Glass("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("frobnicate"), std::string::npos);
}

TEST(CliBadInput, DeformHandleCountMismatchNamesFiles) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/g.obj", GridMesh(3, 3)).ok());
  test::WriteText(dir + "/moved.txt", "1 2 3\n");
  test::WriteText(dir + "/to.txt", "0 0 0\n1 1 1\n");
  const CliRun r = Glass("deform --mesh " + dir + "/g.obj --moved " + dir + "/moved.txt --to " +
                         dir + "/to.txt --out " + dir + "/o.obj");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("to.txt"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("moved.txt"), std::string::npos) << r.output;
  EXPECT_FALSE(std::ifstream(dir + "/o.obj").good());
}

TEST(CliBadInput, DeformHandleOutOfRange) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/g.obj", GridMesh(3, 3)).ok());
  test::WriteText(dir + "/moved.txt", "99\n");
  test::WriteText(dir + "/to.txt", "0 0 0\n");
  const CliRun r = Glass("deform --mesh " + dir + "/g.obj --moved " + dir + "/moved.txt --to " +
                         dir + "/to.txt --out " + dir + "/o.obj");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
}

// Exit codes: 0 success, 1 failure (bad data included), 2 usage (the command line is wrong).
TEST(CliExitCodes, DataErrorsExitOneAndUsageErrorsExitTwo) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/a.obj", GridMesh(2, 2)).ok());
  EXPECT_EQ(Glass("energy /nonexistent/rest.obj /nonexistent/def.obj").code, 1);  // data
  EXPECT_EQ(Glass("energy " + dir + "/a.obj").code, 2);                           // one positional
  EXPECT_EQ(Glass("energy " + dir + "/a.obj " + dir + "/a.obj --weights bogus").code, 2);
  EXPECT_EQ(Glass("energy " + dir + "/a.obj " + dir + "/a.obj").code, 0);
  EXPECT_EQ(Glass("sample --model m.vae --count 10 --out o --seed x").code, 2);  // not an integer
}

// Stray positionals are usage errors and -h prints the help: `glass augment -h` must never start
// a run.
TEST(CliExitCodes, StrayArgumentsAreUsageErrorsAndDashHHelps) {
  const std::string dir = test::TempDir();
  CliRun r = Glass("augment -h --out " + dir + "/run");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.output.find("usage: glass augment"), std::string::npos) << r.output;
  r = Glass("augment stray --out " + dir + "/run");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unexpected argument 'stray'"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/run"));
}

// Flag values out of range are usage errors, before any work.
TEST(CliExitCodes, OutOfRangeFlagValuesAreUsageErrors) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/g.obj", GridMesh(3, 3)).ok());
  test::WriteText(dir + "/moved.txt", "0\n");
  test::WriteText(dir + "/to.txt", "0 0 1\n");
  const std::string deform = "deform --mesh " + dir + "/g.obj --moved " + dir + "/moved.txt --to " +
                             dir + "/to.txt --out " + dir + "/o.obj";
  CliRun r = Glass(deform + " --tol 0");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--tol"), std::string::npos) << r.output;
  r = Glass(deform + " --max-iters -3");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--max-iters"), std::string::npos) << r.output;
  r = Glass("sample --model m.vae --count 10 --out o --scale -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--scale"), std::string::npos) << r.output;
  r = Glass("sample --model m.vae --count 2000000000 --out o");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--count"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir + "/o.obj"));
}

// A rest mesh whose ARAP weights are undefined is an error, not "relative -nan" with exit 0.
TEST(CliBadInput, DegenerateOrFacelessRestMeshIsAnError) {
  const std::string dir = test::TempDir();
  test::WriteText(dir + "/col.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n");
  CliRun r = Glass("energy " + dir + "/col.obj " + dir + "/col.obj");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("face 0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("degenerate"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("nan"), std::string::npos) << r.output;
  test::WriteText(dir + "/same.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n");
  r = Glass("energy " + dir + "/same.obj " + dir + "/same.obj");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("same.obj"), std::string::npos) << r.output;
  test::WriteText(dir + "/nof.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  r = Glass("energy " + dir + "/nof.obj " + dir + "/nof.obj");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("no faces"), std::string::npos) << r.output;
  test::WriteText(dir + "/moved.txt", "0\n");
  test::WriteText(dir + "/to.txt", "0 0 1\n");
  r = Glass("deform --mesh " + dir + "/col.obj --moved " + dir + "/moved.txt --to " + dir +
            "/to.txt --out " + dir + "/o.obj");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("degenerate"), std::string::npos) << r.output;
}

// A FIFO given as a mesh is refused at once instead of blocking forever.
TEST(CliBadInput, AFifoIsRefusedNotWaitedOn) {
  const std::string dir = test::TempDir();
  const std::string fifo = dir + "/pipe.obj";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const CliRun r = Glass("energy " + fifo + " " + fifo);  // would hang before
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("not a regular file"), std::string::npos) << r.output;
}

// glass solvers: one JSON row per solver, field by field, and the table's rows.
TEST(Cli, SolversCertifiesEverySolverFieldByField) {
  const std::string dir = test::TempDir();
  const Mesh m = TubeMesh(12, 10, 1.0, 4.0);
  MatrixX3d to;
  WriteTubeHandles(dir, m, &to);
  const std::string problem = "solvers --mesh " + dir + "/tube.off --fixed " + dir +
                              "/fixed.txt --moved " + dir + "/moved.txt --to " + dir + "/to.txt";
  std::string progress;  // stderr: one line per solver as it finishes; stdout stays JSON
  const CliRun r = test::RunGlassSplit(problem + " --threads 1 --json", &progress);
  ASSERT_EQ(r.code, 0) << r.output << progress;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_NE(progress.find("solvers: 1 of 11, local-global: ok in "), std::string::npos) << progress;
  EXPECT_NE(progress.find("solvers: 11 of 11, ceres-reduced-gn-plain-start: ok in "),
            std::string::npos)
      << progress;
  EXPECT_EQ(j["vertices"], m.V.rows());
  ASSERT_EQ(j["solvers"].size(), 11u);
  EXPECT_EQ(j["solvers"][0]["solver"], "local-global");
  EXPECT_EQ(j["solvers"][1]["solver"], "anderson");
  EXPECT_EQ(j["solvers"][2]["solver"], "newton");
  EXPECT_EQ(j["solvers"][8]["solver"], "ceres-autodiff-sparse-normal");
  EXPECT_EQ(j["solvers"][9]["solver"], "ceres-reduced-plain-start");
  EXPECT_EQ(j["solvers"][10]["solver"], "ceres-reduced-gn-plain-start");
  double best = 1e300, min_gap = 1.0;
  for (const auto& row : j["solvers"]) best = std::min(best, row["energy"].get<double>());
  for (size_t k = 0; k < j["solvers"].size(); ++k) {
    const auto& row = j["solvers"][k];
    SCOPED_TRACE(row["solver"].get<std::string>());
    if (k < 3 || k >= 9) {
      EXPECT_EQ(row["status"], "ok");
      EXPECT_LE(row["relative_gradient"].get<double>(), 1e-8);
    }
    const double e = row["energy"], gap = row["gap"];
    EXPECT_NEAR(gap, (e - best) / best, 1e-15);
    min_gap = std::min(min_gap, gap);
    EXPECT_LT(gap, 1e-7);
    EXPECT_NEAR(row["relative_energy"].get<double>(), e / ArapEnergy(m.V, m.F).rest_norm(), 1e-14);
    const double g = row["gradient_norm"], g0 = row["initial_gradient_norm"],
                 scale = row["gradient_scale"];
    EXPECT_NEAR(row["relative_gradient"].get<double>(), g / std::max(g0, scale), 1e-18);
    EXPECT_DOUBLE_EQ(scale, ArapEnergy(m.V, m.F).gradient_scale());
    EXPECT_EQ(row["positive_definite"], true);
    const std::vector<double> eig = row["smallest_eigenvalues"];
    ASSERT_EQ(eig.size(), 3u);
    EXPECT_GT(eig[0], 0.0);
    EXPECT_LE(eig[0], eig[1]);
    EXPECT_LE(eig[1], eig[2]);
    EXPECT_GT(row["iterations"].get<int>() + row["inner_iterations"].get<int>(), 0);
    EXPECT_GT(row["seconds"].get<double>(), 0.0);
    EXPECT_EQ(row["threads"], 1);
  }
  EXPECT_EQ(min_gap, 0.0);
  // The table: a header and one line per solver.
  std::string table_progress;
  const CliRun t = test::RunGlassSplit(problem + " --threads 1 --no-ceres", &table_progress);
  ASSERT_EQ(t.code, 0) << t.output;
  EXPECT_NE(table_progress.find("solvers: 3 of 3, newton: ok in "), std::string::npos)
      << table_progress;
  EXPECT_EQ(t.output.find("solver "), 0u) << t.output;
  for (const char* name : {"\nlocal-global ", "\nanderson ", "\nnewton "})
    EXPECT_NE(t.output.find(name), std::string::npos) << t.output;
  EXPECT_EQ(t.output.find("ceres"), std::string::npos);
  EXPECT_EQ(Glass("solvers --mesh " + dir + "/tube.off").code, 2);
  // The pair form: a candidate between τ and the reject level; one row per projection solver.
  Mesh cand = m;
  for (int i = 0; i < cand.V.rows(); ++i) cand.V(i, 0) += 0.02 * std::sin(7.0 * i);  // E_rel ≈ 3e-4
  ASSERT_TRUE(WriteMesh(dir + "/cand.off", cand).ok());
  std::string pair_progress;
  const CliRun pr = test::RunGlassSplit(
      "solvers --rest " + dir + "/tube.off --candidate " + dir + "/cand.off --json",
      &pair_progress);
  ASSERT_EQ(pr.code, 0) << pr.output << pair_progress;
  const nlohmann::json pj = nlohmann::json::parse(pr.output);
  ASSERT_EQ(pj["solvers"].size(), 4u);
  EXPECT_NE(pair_progress.find("solvers: 4 of 4, ceres-autodiff: ok in "), std::string::npos)
      << pair_progress;
  for (const auto& row : pj["solvers"]) {
    EXPECT_EQ(row["status"], "ok");
    EXPECT_EQ(row["has_result"], true);
    EXPECT_LE(row["relative_energy"].get<double>(), 1e-5 * (1 + 1e-12));
    EXPECT_GT(row["distance"].get<double>(), 0.0);
    EXPECT_GT(row["mu"].get<double>(), 0.0);
    EXPECT_EQ(row["positive_definite"], true);
    // positive_definite is the proximal Hessian's, 2I + μ∇²E; smallest_eigenvalues are ∇²E's.
    const std::vector<double> eig = row["smallest_eigenvalues"];
    ASSERT_FALSE(eig.empty());
    EXPECT_DOUBLE_EQ(row["proximal_smallest_eigenvalue"].get<double>(),
                     2.0 + row["mu"].get<double>() * eig[0]);
    EXPECT_GT(row["proximal_smallest_eigenvalue"].get<double>(), 0.0);
  }
  const CliRun text = Glass("solvers --rest " + dir + "/tube.off --candidate " + dir + "/cand.off");
  EXPECT_NE(text.output.find("eigenvalues of hess(E)"), std::string::npos) << text.output;
  // A τ no weight reaches: no solver has a result. Their gaps, distances, μ and gradients are
  // null / "-" (not 0, which read as the best), and the table says why each stopped.
  const std::string unreachable =
      "solvers --rest " + dir + "/tube.off --candidate " + dir + "/cand.off --tol 1e-30";
  std::string ignored;
  const CliRun nj = test::RunGlassSplit(unreachable + " --json", &ignored);
  ASSERT_EQ(nj.code, 0) << nj.output;
  const nlohmann::json none = nlohmann::json::parse(nj.output);
  ASSERT_EQ(none["solvers"].size(), 4u);
  for (const auto& row : none["solvers"]) {
    EXPECT_EQ(row["status"], "cap");
    EXPECT_EQ(row["has_result"], false);
    for (const char* key :
         {"gap", "distance", "mu", "gradient_norm", "relative_gradient", "positive_definite"})
      EXPECT_TRUE(row[key].is_null()) << key << " " << row.dump();
    EXPECT_NE(row["message"].get<std::string>().find("τ lies below what round-off"),
              std::string::npos)
        << row["message"];
  }
  const CliRun nt = test::RunGlassSplit(unreachable, &ignored);
  std::istringstream lines(nt.output);
  std::string header, line;
  std::getline(lines, header);
  for (const char* name : {"local-global", "newton", "ceres-analytic", "ceres-autodiff"}) {
    ASSERT_TRUE(std::getline(lines, line)) << nt.output;
    std::istringstream cells(line);
    std::string distance, mu, solver, status, energy, gap;
    cells >> distance >> mu >> solver >> status >> energy >> gap;
    EXPECT_EQ(distance + " " + mu + " " + solver + " " + status + " " + gap,
              std::string("- - ") + name + " cap -");
  }
  for (const char* name : {"\nlocal-global: cap: projection: E_rel stays at ",
                           "\nceres-autodiff: cap: projection: E_rel stays at "})
    EXPECT_NE(nt.output.find(name), std::string::npos) << nt.output;
  EXPECT_EQ(Glass("solvers --rest " + dir + "/tube.off --candidate " + dir + "/cand.off --mesh " +
                  dir + "/tube.off")
                .code,
            2);
  const CliRun feasible =
      Glass("solvers --rest " + dir + "/tube.off --candidate " + dir + "/tube.off");
  EXPECT_EQ(feasible.code, 1);
  EXPECT_NE(feasible.output.find("already feasible"), std::string::npos) << feasible.output;
}

// Only moved handles and a rigid motion of them: the exact answer is reached and reported as
// success (exit 0), with both solvers.
TEST(Cli, DeformWithOnlyMovedHandlesSucceeds) {
  const std::string dir = test::TempDir();
  const Mesh grid = GridMesh(4, 4);
  ASSERT_TRUE(WriteMesh(dir + "/g.obj", grid).ok());
  test::WriteText(dir + "/moved.txt", "0 5 10\n");
  std::string to;
  for (int v : {0, 5, 10})
    to += std::to_string(grid.V(v, 0) + 1) + " " + std::to_string(grid.V(v, 1) + 2) + " " +
          std::to_string(grid.V(v, 2) + 3) + "\n";
  test::WriteText(dir + "/to.txt", to);
  for (const char* solver : {"newton", "local-global"}) {
    const CliRun r = Glass("deform --mesh " + dir + "/g.obj --moved " + dir + "/moved.txt --to " +
                           dir + "/to.txt --out " + dir + "/o.obj --solver " + solver);
    EXPECT_EQ(r.code, 0) << solver << ": " << r.output;
  }
}

// A mesh file given to --data is that one pose, not a list of file names.
TEST(Cli, DecimateDataMayBeOneMeshFile) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/g.obj", GridMesh(12, 12)).ok());
  const CliRun r = Glass("decimate --data " + dir + "/g.obj --vertices 60 --out " + dir + "/low");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/low/map.txt")) << r.output;
}

// Any exception left in a command is a message and exit 1 from main's handler, never an abort
// (134): a model file that is not one exercises LibTorch's readers.
// The README's command section against the binary: every command it documents exists, every flag
// it names is in that command's --help, `glass help CMD` is `glass CMD --help`, and every
// command the binary has is documented.
TEST(CliHelp, ReadmeCommandSectionMatchesEveryCommandsHelp) {
  std::ifstream in(std::string(GLASS_SOURCE_DIR) + "/README.md");
  ASSERT_TRUE(in) << "README.md not found";
  std::map<std::string, std::set<std::string>> flags;  // command → flags the README names
  std::string line, command;
  bool section = false, block = false;
  while (std::getline(in, line)) {
    if (line == "## Command line") section = true;
    if (!section) continue;
    if (line.rfind("```", 0) == 0) {
      if (block) break;  // the section's first code block is the command list
      block = true;
      continue;
    }
    if (!block) continue;
    if (line.rfind("glass ", 0) == 0) {
      command = line.substr(6, line.find(' ', 6) - 6);
      flags[command];
    }
    // A flag belongs to the command the line names last before it ("… with glass train
    // --sigma 0" in baseline's entry is train's flag).
    static const std::regex token(R"(glass ([a-z]+)|--[a-z][a-z0-9-]*)");
    std::string owner = command;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), token);
         it != std::sregex_iterator(); ++it) {
      if ((*it)[1].matched)
        owner = (*it)[1].str();
      else
        flags[owner].insert(it->str());
    }
  }
  ASSERT_GE(flags.size(), 15u) << "README command section not found or incomplete";
  const CliRun list = Glass("help");
  ASSERT_EQ(list.code, 0) << list.output;
  for (const auto& [cmd, names] : flags) {
    if (cmd == "help") continue;  // `glass help [CMD]` itself
    SCOPED_TRACE(cmd);
    EXPECT_NE(list.output.find("\n  " + cmd + " "), std::string::npos) << list.output;
    const CliRun help = Glass(cmd + " --help");
    ASSERT_EQ(help.code, 0) << help.output;
    EXPECT_EQ(Glass("help " + cmd).output, help.output);
    for (const std::string& f : names) {
      const std::regex listed("\n  " + f + "( |\n)");
      EXPECT_TRUE(std::regex_search(help.output, listed))
          << f << " missing from glass " << cmd << " --help:\n"
          << help.output;
    }
  }
  // The reverse: every command glass lists is in the README.
  std::istringstream commands(list.output.substr(list.output.find("commands:")));
  for (std::string l; std::getline(commands, l);) {
    if (l.rfind("  ", 0) != 0 || l.size() < 3 || l[2] == ' ') continue;
    const std::string cmd = l.substr(2, l.find(' ', 2) - 2);
    if (cmd == "help") continue;
    EXPECT_TRUE(flags.count(cmd)) << "glass " << cmd << " is not in the README";
  }
}

TEST(CliBadInput, UnknownFlagAndCommandSuggestTheClosest) {
  CliRun r = Glass("deform --mesh a.obj --moved m --to t --out o --tool 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown option --tool (did you mean '--tol'?)"), std::string::npos)
      << r.output;
  r = Glass("deforn --mesh a.obj");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown command 'deforn' (did you mean 'deform'?)"), std::string::npos)
      << r.output;
  r = Glass("help deforn");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("did you mean 'deform'?"), std::string::npos) << r.output;
}

TEST(CliBadInput, NoCommandAborts) {
  const std::string dir = test::TempDir();
  test::WriteText(dir + "/m.vae", "not a model");
  const CliRun r = Glass("sample --model " + dir + "/m.vae --count 2 --out " + dir + "/s");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("m.vae"), std::string::npos) << r.output;
}

// A thread count past any machine is a usage error on every command that takes one (100000
// reached libgomp and overflowed its stack), and so is a negative one; train's and
// compare's --threads set the config key train.threads, which the message names.
TEST(CliBadInput, ThreadCountOutOfRangeIsAUsageErrorOnEveryCommand) {
  const std::string dir = test::TempDir();
  const std::string mesh = dir + "/m.obj";
  test::WriteText(mesh, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::pair<std::string, std::string> cases[] = {
      {"augment --out " + dir + "/run --target 6 --threads 100000", "--threads = 100000"},
      {"augment --out " + dir + "/run --resume --target 9 --threads 100000", "--threads = 100000"},
      {"eval --generated builtin:tentacle --holdout builtin:tentacle --threads -1",
       "--threads = -1"},
      {"solvers --mesh " + mesh + " --moved 0 --to 0,0,0 --threads 100000", "--threads = 100000"},
      {"train --data builtin:tentacle --out " + dir + "/m.vae --threads 2000",
       "train.threads = 2000"},
      {"compare --data builtin:tentacle --holdout builtin:tentacle-between --out " + dir +
           "/cmp --threads 100000",
       "train.threads = 100000"},
  };
  for (const auto& [args, what] : cases) {
    const CliRun r = Glass(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(what + ": must be in [0, 1024] (0 = all cores)"), std::string::npos)
        << args << "\n"
        << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/run"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/cmp"));
}

}  // namespace
}  // namespace glass
