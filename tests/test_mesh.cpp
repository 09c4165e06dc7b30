#include <gtest/gtest.h>

#include <cmath>

#include "common/mesh.h"

namespace glass {
namespace {

TEST(BoundingBoxDiagonal, IsTheAxisAlignedBoxDiagonalByHand) {
  MatrixX3d V(3, 3);
  V << 1, 2, 3,  //
      4, 6, 3,   //
      2, 3, 3;   // extent (3, 4, 0): length 5; the middle point changes nothing
  EXPECT_DOUBLE_EQ(BoundingBoxDiagonal(V), 5.0);
  EXPECT_DOUBLE_EQ(BoundingBoxDiagonal(V.topRows(1)), 0.0);  // one point has no extent
}

// Axis-aligned, not rotation-invariant: the unit square's box diagonal is √2, the same square
// turned by 45° about z fills a box of side √2 and diagonal 2.
TEST(BoundingBoxDiagonal, DependsOnOrientation) {
  MatrixX3d square(4, 3);
  square << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  EXPECT_NEAR(BoundingBoxDiagonal(square), std::sqrt(2.0), 1e-15);
  const double c = std::cos(M_PI / 4), s = std::sin(M_PI / 4);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  const MatrixX3d turned = square * R.transpose();
  EXPECT_NEAR(BoundingBoxDiagonal(turned), 2.0, 1e-15);
}

}  // namespace
}  // namespace glass
