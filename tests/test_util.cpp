#include "test_util.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

namespace glass::test {

namespace fs = std::filesystem;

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

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

}  // namespace glass::test
