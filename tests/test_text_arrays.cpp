#include <gtest/gtest.h>

#include <random>

#include "io/text_arrays.h"
#include "test_util.h"

namespace glass {
namespace {

TEST(TextArrays, IndexFileWithComments) {
  const std::string p = test::TempDir() + "/idx.txt";
  test::WriteText(p, "# handles\n0 1 2\n\n17 # tip\n");
  Result<std::vector<int>> r = ReadIndexFile(p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, (std::vector<int>{0, 1, 2, 17}));
}

TEST(TextArrays, PositionFileRoundTrip) {
  const std::string p = test::TempDir() + "/pos.txt";
  MatrixX3d X(2, 3);
  X << 0.1, 1.0 / 3.0, -2, 1e-17, 5, 6;
  ASSERT_TRUE(WritePositionFile(p, X).ok());
  Result<MatrixX3d> r = ReadPositionFile(p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, X);
}

TEST(TextArraysBadInput, NegativeIndex) {
  const std::string p = test::TempDir() + "/idx.txt";
  test::WriteText(p, "1\n-4\n");
  Result<std::vector<int>> r = ReadIndexFile(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("idx.txt:2"), std::string::npos) << r.status().message();
}

TEST(TextArraysBadInput, WrongColumnCount) {
  const std::string p = test::TempDir() + "/pos.txt";
  test::WriteText(p, "1 2 3\n4 5\n");
  Result<MatrixX3d> r = ReadPositionFile(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("pos.txt:2"), std::string::npos) << r.status().message();
}

TEST(TextArraysBadInput, EmptyFiles) {
  const std::string dir = test::TempDir();
  test::WriteText(dir + "/a.txt", "# nothing\n");
  EXPECT_FALSE(ReadIndexFile(dir + "/a.txt").ok());
  EXPECT_FALSE(ReadPositionFile(dir + "/a.txt").ok());
  EXPECT_FALSE(ReadIndexFile(dir + "/missing.txt").ok());
}

TEST(CodesCsv, RoundTripIsLossless) {
  Codes c;
  c.ids = {"7", "sample_0001"};
  c.Z.resize(2, 3);
  c.Z << 0.1, -1.0 / 3.0, 1e-300, 2.5, 0, -7.25;
  const std::string text = FormatCodesCsv(c);
  EXPECT_EQ(text.substr(0, text.find('\n')), "id,z_0,z_1,z_2");
  Result<Codes> back = ParseCodesCsv(text, "codes.csv");
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->ids, c.ids);
  EXPECT_EQ(back->Z, c.Z);  // bit for bit
}

TEST(CodesCsvBadInput, WrongHeaderRaggedRowAndBadNumberAreNamed) {
  struct Case {
    const char* text;
    const char* error;
  };
  for (const Case& k : {Case{"", "codes.csv: empty"},
                        Case{"name,z0\na,1\n", "codes.csv: line 1: expected the header"},
                        Case{"id,z_0,z_1\na,1\n", "codes.csv: line 2: 2 fields, the header has 3"},
                        Case{"id,z_0\na,1x\n", "codes.csv: line 2: z_0 '1x' is not a finite number"},
                        Case{"id,z_0\na,nan\n", "'nan' is not a finite number"}}) {
    Result<Codes> r = ParseCodesCsv(k.text, "codes.csv");
    ASSERT_FALSE(r.ok()) << k.text;
    EXPECT_EQ(r.status().code(), StatusCode::kParseError);
    EXPECT_NE(r.status().message().find(k.error), std::string::npos) << r.status().message();
  }
}

// Fuzz: truncations and flipped bytes (seeded) of a valid codes.csv end in a value or a Status.
TEST(CodesCsvBadInput, MutatedFilesEndInAValueOrAStatus) {
  Codes c;
  c.ids = {"0", "1", "2"};
  c.Z = Eigen::MatrixXd::Random(3, 4);
  const std::string valid = FormatCodesCsv(c);
  std::mt19937 rng(12);
  std::uniform_int_distribution<size_t> pos(0, valid.size() - 1);
  for (int k = 0; k < 300; ++k) {
    std::string m = k < 60 ? valid.substr(0, valid.size() * k / 60) : valid;
    if (k >= 60)
      for (int f = 0; f <= k % 4; ++f) m[pos(rng)] = static_cast<char>(rng() & 0xFF);
    Result<Codes> r = ParseCodesCsv(m, "codes.csv");
    if (r.ok())
      EXPECT_EQ(r->ids.size(), static_cast<size_t>(r->Z.rows()));
    else
      EXPECT_NE(r.status().message().find("codes.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace glass
