#include "test_util.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "common/process.h"
#include "io/mesh_io.h"
#include "shapes/primitives.h"
#include "shapes/tentacle.h"

namespace glass::test {

namespace fs = std::filesystem;

namespace {
// The tests' process settings, as the glass executables' main makes them (common/process.h).
const bool kProcessConfigured = (ConfigureProcess(), true);
}  // namespace

std::string TempDir() {
  static std::atomic<int> counter{0};
  const fs::path p = fs::temp_directory_path() /
                     ("glass-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

std::string CgalMesh(const std::string& name) {
  const std::string tarball = "/usr/share/doc/libcgal-dev/data.tar.gz";
  if (!fs::exists(tarball)) {
    ADD_FAILURE() << tarball << " missing: run scripts/install-deps.sh (package libcgal-demo)";
    return "";
  }
  static const std::string dir = TempDir();
  const std::string path = dir + "/data/meshes/" + name;
  if (!fs::exists(path)) {
    const std::string cmd = "tar -xzf " + tarball + " -C " + dir + " data/meshes/" + name;
    if (std::system(cmd.c_str()) != 0)
      ADD_FAILURE() << "cannot extract " << name << " from " << tarball;
  }
  return path;
}

std::string SharedDataDir() {
  const fs::path p = fs::path(GLASS_SOURCE_DIR) / ".." / "shared" / "data";
  return fs::is_directory(p) ? fs::canonical(p).string() : "";
}

MatrixX3d Perturb(const MatrixX3d& V, double scale, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  MatrixX3d X = V;
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (int c = 0; c < 3; ++c) X(i, c) += scale * n(rng);
  return X;
}

Eigen::Matrix3d RandomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d QuarterTurnZ() {
  Eigen::Matrix3d R;
  R << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  return R;
}

void WriteText(const std::string& path, const std::string& text) {
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::vector<MatrixX3d> BentTubePoses(const std::vector<double>& angles, int rings, int per_ring,
                                     MatrixX3i* F) {
  const Mesh tube = TubeMesh(rings, per_ring, 1.0, 4.0);
  *F = tube.F;
  std::vector<MatrixX3d> poses;
  for (double angle : angles) {
    MatrixX3d X = tube.V;
    // z in [0, 4]: the half z > 2 rotates by `angle` about the y axis through (0, 0, 2), blended
    // over a short band so the bend is smooth.
    for (Eigen::Index v = 0; v < X.rows(); ++v) {
      const double z = tube.V(v, 2);
      const double t = std::clamp((z - 1.5) / 1.0, 0.0, 1.0), a = angle * t * t * (3 - 2 * t);
      const double x = tube.V(v, 0), dz = z - 2.0;
      X(v, 0) = std::cos(a) * x + std::sin(a) * dz;
      X(v, 2) = 2.0 - std::sin(a) * x + std::cos(a) * dz;
    }
    poses.push_back(X);
  }
  return poses;
}

Mesh UnitSquare() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  return m;
}

CliRun RunGlass(const std::string& args) {
  return RunShell(std::string(GLASS_BINARY) + " " + args);
}

CliRun RunGlassSplit(const std::string& args, std::string* err) {
  const std::string err_file = TempDir() + "/stderr.txt";
  // The group's own redirection of stderr wins over RunShell's 2>&1 after it.
  CliRun r = RunShell("{ " + std::string(GLASS_BINARY) + " " + args + " 2>" + err_file + "; }");
  std::ifstream in(err_file);
  err->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return r;
}

TentacleFixture MakeTentacleFixture(const std::string& config_json) {
  TentacleFixture s;
  s.dir = TempDir();
  s.data = s.dir + "/poses";
  std::filesystem::create_directories(s.data);
  const PoseSet set = TentaclePoses(9, 8);
  for (size_t p = 0; p < set.poses.size(); ++p)
    EXPECT_TRUE(WriteMesh(s.data + "/" + set.names[p] + ".obj", {set.poses[p], set.F}).ok());
  s.config = s.dir + "/tiny.json";
  WriteText(s.config, config_json);
  return s;
}

CliRun RunShell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WEXITSTATUS(status), out};
}

DeformationProblem SmallBendProblem() {
  DeformationProblem p;
  p.mesh = TubeMesh(24, 16, 1.0, 6.0);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  p.targets.resize(32, 3);
  for (int j = 0; j < 16; ++j) {
    p.fixed.push_back(j);
    p.fixed.push_back(23 * 16 + j);
  }
  for (int j = 0; j < 16; ++j) {
    p.targets.row(2 * j) = p.mesh.V.row(j);
    p.targets.row(2 * j + 1) =
        (p.mesh.V.row(23 * 16 + j) - Eigen::RowVector3d(0, 0, 3)) * R.transpose() +
        Eigen::RowVector3d(0, 0, 3);
  }
  p.initial = p.mesh.V;
  for (size_t k = 0; k < p.fixed.size(); ++k) p.initial.row(p.fixed[k]) = p.targets.row(k);
  return p;
}

}  // namespace glass::test
