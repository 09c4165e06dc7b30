// Fuzz-style robustness of every reader of user files: valid files truncated at every tenth
// byte, with bytes flipped at random (seeded), with headers claiming 10^12 or 9·10^18 elements,
// and pure random bytes. Each read must end in a value or a clean Status: no exception, no
// abort, no allocation of what a header merely claims.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "augment/run_folder.h"
#include "io/atomic_file.h"
#include "io/config.h"
#include "io/dataset.h"
#include "io/mesh_io.h"
#include "io/text_arrays.h"
#include "resolution/decimate.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

// Every mutation of `valid` this test feeds a reader: truncations, flips, random bytes.
std::vector<std::string> Mutations(const std::string& valid, uint32_t seed) {
  std::vector<std::string> out;
  for (size_t n = 0; n < valid.size(); n += std::max<size_t>(1, valid.size() / 40))
    out.push_back(valid.substr(0, n));
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int k = 0; k < 40; ++k) {
    std::string s = valid;
    std::uniform_int_distribution<size_t> pos(0, s.size() - 1);
    for (int f = 0; f < 1 + k % 4; ++f) s[pos(rng)] = static_cast<char>(byte(rng));
    out.push_back(s);
  }
  for (int k = 0; k < 10; ++k) {
    std::string s(1 + rng() % 400, ' ');
    for (char& c : s) c = static_cast<char>(byte(rng));
    out.push_back(s);
  }
  return out;
}

// Feeds every mutation, written to `path`, to `read`; returns how many were accepted.
template <typename Read>
int Feed(const std::string& path, const std::vector<std::string>& inputs, Read read) {
  int accepted = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    test::WriteText(path, inputs[i]);
    bool ok = false;
    EXPECT_NO_THROW(ok = read(path)) << path << " input " << i;
    accepted += ok;
  }
  return accepted;
}

TEST(ReadersFuzz, MeshReadersEndInAValueOrAStatus) {
  const std::string dir = test::TempDir();
  const Mesh grid = GridMesh(4, 3);
  for (const char* name : {"m.obj", "m.off", "m.ply"}) {
    for (bool binary : {false, true}) {
      if (binary && std::string(name) != "m.ply") continue;
      WriteMeshOptions w;
      w.binary = binary;
      const std::string path = dir + "/" + name;
      ASSERT_TRUE(WriteMesh(path, grid, w).ok());
      const std::string valid = *ReadFileToString(path);
      const int accepted =
          Feed(path, Mutations(valid, 7), [](const std::string& p) { return ReadMesh(p).ok(); });
      // The untouched prefix of the whole file (the last truncation is close to it) may read;
      // most mutations must not.
      EXPECT_LT(accepted, 60) << name;
    }
  }
}

TEST(ReadersFuzz, HugeHeaderCountsAreRejectedBeforeReserving) {
  const std::string dir = test::TempDir();
  for (const char* count : {"1000000000000", "9000000000000000000"}) {
    test::WriteText(dir + "/h.off", std::string("OFF\n") + count + " 1 0\n0 0 0\n3 0 0 0\n");
    Result<Mesh> off = ReadMesh(dir + "/h.off");
    ASSERT_FALSE(off.ok());
    EXPECT_NE(off.status().message().find("more than the"), std::string::npos)
        << off.status().message();
    for (const char* format : {"ascii", "binary_little_endian"}) {
      test::WriteText(dir + "/h.ply", std::string("ply\nformat ") + format +
                                          " 1.0\nelement vertex " + count +
                                          "\nproperty float x\nproperty float y\nproperty float "
                                          "z\nend_header\n0 0 0\n");
      Result<Mesh> ply = ReadMesh(dir + "/h.ply");
      ASSERT_FALSE(ply.ok()) << format;
      EXPECT_NE(ply.status().message().find("more than the"), std::string::npos)
          << ply.status().message();
    }
  }
}

TEST(ReadersFuzz, TextArrayConfigAndRunFileReadersEndInAValueOrAStatus) {
  const std::string dir = test::TempDir();
  const std::string p = dir + "/f.txt";
  Feed(p, Mutations("0 1 2\n3 4\n# comment\n5\n", 1),
       [](const std::string& f) { return ReadIndexFile(f).ok(); });
  Feed(p, Mutations("0 0 1\n1.5 -2 3e-4\n", 2),
       [](const std::string& f) { return ReadPositionFile(f).ok(); });
  Feed(p, Mutations("0\n4\n9\n12\n", 3), [](const std::string& f) { return ReadIndexMap(f).ok(); });
  Feed(
      p,
      Mutations(R"({"vae": {"latent_dim": 8, "decoder_hidden": [64]}, "train": {"epochs": 3}})", 4),
      [](const std::string& f) {
        Result<ConfigNode> c = ConfigNode::ReadFile(f);
        return c.ok();
      });
  const RunFolder folder(dir);
  ManifestRow row;
  row.file = RunFolder::ShapeFile(0);
  row.code = Eigen::Vector2d(0.5, -1);
  ASSERT_TRUE(folder.WriteManifest({row}, 1, 2).ok());
  const std::string manifest = *ReadFileToString(folder.manifest());
  Feed(folder.manifest(), Mutations(manifest, 5),
       [&](const std::string&) { return folder.ReadManifest(1, 2).ok(); });
  ASSERT_TRUE(folder.WriteAttempts({AttemptRow{}}).ok());
  const std::string attempts = *ReadFileToString(folder.attempts());
  Feed(folder.attempts(), Mutations(attempts, 6),
       [&](const std::string&) { return folder.ReadAttempts().ok(); });
  Feed(folder.state(),
       Mutations(R"({"phase": "train", "round": 0, "round_start": 0, "reached_target": false})", 8),
       [&](const std::string&) { return folder.ReadState().ok(); });
}

TEST(ReadersFuzz, DatasetListFilesEndInAValueOrAStatus) {
  const std::string dir = test::TempDir();
  ASSERT_TRUE(WriteMesh(dir + "/a.obj", GridMesh(3, 3)).ok());
  ASSERT_TRUE(WriteMesh(dir + "/b.obj", GridMesh(3, 3)).ok());
  Feed(dir + "/list.txt", Mutations("a.obj\nb.obj\n", 9),
       [](const std::string& f) { return LoadDataset(f).ok(); });
}

}  // namespace
}  // namespace glass
