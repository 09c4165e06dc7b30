#include <gtest/gtest.h>

#include "io/normalization.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

TEST(Normalization, UnitDiagonalCentredBox) {
  MatrixX3d V(2, 3);
  V << 1, 2, 3, 4, 6, 3;  // box diagonal (3, 4, 0): length 5
  Result<Normalization> n = FitBoundingBox(V);
  ASSERT_TRUE(n.ok());
  EXPECT_DOUBLE_EQ(n->scale, 0.2);
  EXPECT_EQ(n->center, Eigen::RowVector3d(2.5, 4, 3));
  const MatrixX3d W = n->Apply(V);
  EXPECT_NEAR(BoundingBoxDiagonal(W), 1.0, 1e-15);
  EXPECT_NEAR((0.5 * (W.colwise().maxCoeff() + W.colwise().minCoeff())).norm(), 0.0, 1e-15);
}

TEST(Normalization, InverseRestoresInputUnits) {
  const MatrixX3d V =
      test::Perturb(CubeSphereMesh(3, 7.5).V, 0.3, 2).rowwise() + Eigen::RowVector3d(100, -3, 2);
  Result<Normalization> n = FitBoundingBox(V);
  ASSERT_TRUE(n.ok());
  EXPECT_LT((n->Inverse(n->Apply(V)) - V).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Normalization, DatasetWideBoxCoversEveryPose) {
  MatrixX3d A(1, 3), B(1, 3);
  A << 0, 0, 0;
  B << 2, 0, 0;
  Result<Normalization> n = FitBoundingBox(std::vector<MatrixX3d>{A, B}, 2.0);
  ASSERT_TRUE(n.ok());
  EXPECT_DOUBLE_EQ(n->scale, 1.0);
  EXPECT_EQ(n->center, Eigen::RowVector3d(1, 0, 0));
}

TEST(Normalization, JsonRoundTripIsExact) {
  Normalization n;
  n.center << 0.1, -1.0 / 3.0, 1e-300;
  n.scale = M_PI;
  Result<Normalization> r = Normalization::FromJson(n.ToJson(), "n.json");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->center, n.center);
  EXPECT_EQ(r->scale, n.scale);
}

TEST(NormalizationBadInput, DegenerateBox) {
  MatrixX3d V = MatrixX3d::Ones(4, 3);
  EXPECT_FALSE(FitBoundingBox(V).ok());
  EXPECT_FALSE(FitBoundingBox(MatrixX3d(0, 3)).ok());
}

TEST(NormalizationBadInput, MalformedJson) {
  Result<Normalization> r = Normalization::FromJson("{\"center\": [1, 2], \"scale\": 1}", "n.json");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("n.json"), std::string::npos);
  EXPECT_FALSE(Normalization::FromJson("{\"center\": [1, 2, 3], \"scale\": -1}", "n.json").ok());
}

}  // namespace
}  // namespace glass
