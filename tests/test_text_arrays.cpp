#include <gtest/gtest.h>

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

}  // namespace
}  // namespace glass
