// shapes.npz: lossless round trip, numpy reads what glass writes, bad archives are named errors.
#include "io/npz.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>

#include "common/format.h"
#include "io/atomic_file.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

ShapeArrays Sample() {
  const Mesh tube = TubeMesh(5, 4, 1.0, 2.0);
  ShapeArrays a;
  a.F = tube.F;
  for (int k = 0; k < 3; ++k) {
    a.shapes.push_back(test::Perturb(tube.V, 0.1, 7 + k));
    a.ids.push_back(10 * k + 1);
  }
  a.shapes[1](0, 0) = 1.0 / 3.0;  // a value that needs all 17 digits
  return a;
}

TEST(Npz, RoundTripIsBitExact) {
  const std::string path = test::TempDir() + "/shapes.npz";
  const ShapeArrays a = Sample();
  ASSERT_TRUE(WriteShapesNpz(path, a).ok());
  Result<ShapeArrays> b = ReadShapesNpz(path);
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_EQ(b->shapes.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(b->shapes[k], a.shapes[k]);
  EXPECT_EQ(b->F, a.F);
  EXPECT_EQ(b->ids, a.ids);
}

// numpy itself (Debian's python3-numpy, which install-deps.sh installs) reads the archive.
TEST(Npz, NumpyLoadsTheArchive) {
  const std::string dir = test::TempDir(), path = dir + "/shapes.npz";
  const ShapeArrays a = Sample();
  ASSERT_TRUE(WriteShapesNpz(path, a).ok());
  const std::string script = dir + "/check.py";
  test::WriteText(script,
                  "import sys, numpy as np\n"
                  "d = np.load(sys.argv[1])\n"
                  "s, f, i = d['shapes'], d['faces'], d['ids']\n"
                  "print(s.dtype, s.shape, f.dtype, f.shape, i.dtype, list(i))\n"
                  "print(repr(float(s[1, 0, 0])), repr(float(s[2, 5, 1])), int(f[3, 2]))\n");
  FILE* p = popen(("/usr/bin/python3 " + script + " " + path + " 2>&1").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, p)) out += buf;
  ASSERT_EQ(pclose(p), 0) << out;
  char expected[512];
  std::snprintf(expected, sizeof expected,
                "float64 (3, 20, 3) int32 (%d, 3) int64 [1, 11, 21]\n%s %s %d\n",
                static_cast<int>(a.F.rows()), "0.3333333333333333",
                FormatNumber(a.shapes[2](5, 1)).c_str(), a.F(3, 2));
  EXPECT_EQ(out, expected);
}

TEST(NpzBadInput, MismatchedShapesAndIdsAreRefused) {
  const std::string path = test::TempDir() + "/x.npz";
  ShapeArrays a = Sample();
  a.ids.pop_back();
  EXPECT_NE(WriteShapesNpz(path, a).message().find("2 ids for 3 shapes"), std::string::npos);
  a = Sample();
  a.shapes[2] = a.shapes[2].topRows(5).eval();
  EXPECT_NE(WriteShapesNpz(path, a).message().find("shape 2 has 5 vertices"), std::string::npos);
  EXPECT_FALSE(std::ifstream(path).good());  // nothing written
}

TEST(NpzBadInput, CorruptOrForeignArchivesAreNamed) {
  const std::string dir = test::TempDir(), path = dir + "/s.npz";
  ASSERT_TRUE(WriteShapesNpz(path, Sample()).ok());
  std::string bytes = *ReadFileToString(path);
  // A flipped data byte fails the CRC; a truncated file has no directory; text is not a zip.
  std::string flipped = bytes;
  flipped[200] ^= 0x55;
  test::WriteText(dir + "/flipped.npz", flipped);
  test::WriteText(dir + "/short.npz", bytes.substr(0, bytes.size() / 2));
  test::WriteText(dir + "/text.npz", "not a zip file at all, just some text here");
  for (const char* f : {"flipped.npz", "short.npz", "text.npz"}) {
    Result<ShapeArrays> r = ReadShapesNpz(dir + "/" + f);
    ASSERT_FALSE(r.ok()) << f;
    EXPECT_NE(r.status().message().find(f), std::string::npos) << r.status().message();
  }
  EXPECT_NE(ReadShapesNpz(dir + "/flipped.npz").status().message().find("CRC"), std::string::npos);
}

// Fuzz: the archive truncated at every 40th of its length, with 1-4 bytes flipped (seeded), and a
// shapes.npy header edited to claim 10^12 shapes (refused before anything is allocated: the
// archive's offsets and CRC no longer match); every read ends in a value or a Status (ASan-clean).
TEST(NpzBadInput, MutatedArchivesEndInAValueOrAStatus) {
  const std::string dir = test::TempDir(), path = dir + "/s.npz";
  ASSERT_TRUE(WriteShapesNpz(path, Sample()).ok());
  const std::string valid = *ReadFileToString(path);
  std::vector<std::string> inputs;
  for (size_t n = 0; n < valid.size(); n += valid.size() / 40) inputs.push_back(valid.substr(0, n));
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> pos(0, valid.size() - 1);
  for (int k = 0; k < 200; ++k) {
    std::string m = valid;
    for (int f = 0; f <= k % 4; ++f) m[pos(rng)] = static_cast<char>(rng() & 0xFF);
    inputs.push_back(m);
  }
  std::string huge = valid;
  const size_t at = huge.find("(3, 20, 3)");
  ASSERT_NE(at, std::string::npos);
  huge.replace(at, 10, "(1000000000000, 20, 3)");
  inputs.push_back(huge);
  int accepted = 0;
  for (const std::string& in : inputs) {
    test::WriteText(dir + "/m.npz", in);
    Result<ShapeArrays> r = ReadShapesNpz(dir + "/m.npz");
    if (r.ok()) {
      ++accepted;
      EXPECT_EQ(r->shapes.size(), r->ids.size());
    } else {
      EXPECT_NE(r.status().message().find("m.npz"), std::string::npos) << r.status().message();
    }
  }
  EXPECT_FALSE(ReadShapesNpz(dir + "/m.npz").ok());  // the huge header, last
  EXPECT_LT(accepted, static_cast<int>(inputs.size()) / 2);  // the CRC catches flipped data
}

}  // namespace
}  // namespace glass
