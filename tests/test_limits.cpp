// The ranges of user-chosen sizes: thread counts and in-memory shape sets.
#include <gtest/gtest.h>

#include "common/limits.h"

namespace glass {
namespace {

TEST(Limits, ThreadCountsFromZeroToTheCapPassAndOthersAreNamed) {
  for (const int t : {0, 1, 2, kMaxThreads}) EXPECT_TRUE(CheckThreadCount("x", t).ok()) << t;
  for (const int t : {-1, kMaxThreads + 1, 100000}) {
    const Status s = CheckThreadCount("train.threads", t);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << t;
    EXPECT_EQ(s.message(),
              "train.threads = " + std::to_string(t) + ": must be in [0, 1024] (0 = all cores)");
  }
}

// 24 bytes per vertex: 1000 shapes of 166666 vertices are 3.99998 GB, of 166667 4.000008 GB.
TEST(Limits, ShapeSetsUpToFourGigabytesFitAndLargerOnesSayHowMuch) {
  EXPECT_TRUE(CheckShapeSetFits("--count", 1000, 166666).ok());
  EXPECT_TRUE(CheckShapeSetFits("--count", 0, 1 << 30).ok());
  const Status over = CheckShapeSetFits("--count", 1000, 166667);
  EXPECT_EQ(over.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(over.message(),
            "--count = 1000: 1000 shapes of 166667 vertices need 4 GB; at most 4 GB at a time");
  // Counts past int's range are computed without overflow.
  const Status huge = CheckShapeSetFits("--samples", 2000000000, 1000);
  EXPECT_EQ(huge.message(),
            "--samples = 2000000000: 2000000000 shapes of 1000 vertices need "
            "48000 GB; at most 4 GB at a time");
}

}  // namespace
}  // namespace glass
