// "Did you mean": edit distance and the closest name.
#include "common/suggest.h"

#include <gtest/gtest.h>

namespace glass {
namespace {

TEST(Suggest, EditDistanceAndClosestName) {
  EXPECT_EQ(EditDistance("", ""), 0);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3);
  EXPECT_EQ(EditDistance("epocs", "epochs"), 1);
  EXPECT_EQ(EditDistance("trian", "train"), 1);  // a transposition
  EXPECT_EQ(EditDistance("abc", ""), 3);
  EXPECT_EQ(ClosestName("epocs", {"sigma", "epochs", "lr"}), "epochs");
  EXPECT_EQ(ClosestName("x", {"sigma", "epochs"}), "");
  EXPECT_EQ(DidYouMean("augmnt", {"augment", "eval"}), " (did you mean 'augment'?)");
}

}  // namespace
}  // namespace glass
