// Shape baselines: the requested number of valid shapes, and the properties that set them apart
// (energy interpolants below linear ones, ARAP interpolation exact on rigid motions).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>

#include "eval/baselines.h"
#include "solvers/arap_energy.h"
#include "test_util.h"

namespace glass {
namespace {

TEST(InterpolationSamples, SpreadsTheCountOverEveryPair) {
  const std::vector<InterpolationSample> s = InterpolationSamples(5, 25);
  ASSERT_EQ(s.size(), 25u);
  std::map<std::pair<int, int>, int> per_pair;
  for (const InterpolationSample& x : s) {
    EXPECT_LT(x.a, x.b);
    EXPECT_GT(x.t, 0.0);
    EXPECT_LT(x.t, 1.0);
    ++per_pair[{x.a, x.b}];
  }
  EXPECT_EQ(per_pair.size(), 10u);
  for (const auto& [p, n] : per_pair) EXPECT_TRUE(n == 2 || n == 3);
  EXPECT_TRUE(InterpolationSamples(1, 10).empty());
}

struct Tubes {
  MatrixX3i F;
  std::vector<MatrixX3d> poses;  // straight and bent by 1.2 rad
};
Tubes Make() {
  Tubes t;
  t.poses = test::BentTubePoses({0.0, 1.2}, 12, 10, &t.F);
  return t;
}

double SumEnergy(const Tubes& t, const MatrixX3d& X) {
  return ArapEnergy(t.poses[0], t.F).RelativeValue(X) +
         ArapEnergy(t.poses[1], t.F).RelativeValue(X);
}

TEST(LinearInterpolants, MidpointOfOnePair) {
  const Tubes t = Make();
  const std::vector<MatrixX3d> x = LinearInterpolants(t.poses, 1);
  ASSERT_EQ(x.size(), 1u);
  EXPECT_LT((x[0] - 0.5 * (t.poses[0] + t.poses[1])).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(EnergyInterpolants, RequestedCountBelowTheLinearInterpolantsEnergy) {
  const Tubes t = Make();
  Result<std::vector<MatrixX3d>> e = EnergyInterpolants(t.poses, t.F, 3);
  ASSERT_TRUE(e.ok()) << e.status().message();
  ASSERT_EQ(e->size(), 3u);
  const std::vector<MatrixX3d> linear = LinearInterpolants(t.poses, 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE((*e)[k].allFinite());
    EXPECT_LT(SumEnergy(t, (*e)[k]), SumEnergy(t, linear[k])) << k;
  }
  // Weighted by t: distinct shapes along the pair, not one minimiser for all.
  EXPECT_GT(((*e)[0] - (*e)[2]).norm(), 0.1 * (t.poses[0] - t.poses[1]).norm());
}

TEST(ArapInterpolants, RequestedCountAndExactOnARigidMotion) {
  const Tubes t = Make();
  Result<std::vector<MatrixX3d>> a = ArapInterpolants(t.poses, t.F, 3);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_EQ(a->size(), 3u);
  // The midpoint is close to the tube truly bent by half the angle, closer than the linear
  // interpolant (which shortens the bend's outer side).
  Result<std::vector<MatrixX3d>> mid = ArapInterpolants(t.poses, t.F, 1);
  ASSERT_TRUE(mid.ok());
  MatrixX3i F;
  MatrixX3d half = test::BentTubePoses({0.6}, 12, 10, &F)[0];
  auto centred = [](MatrixX3d X) {
    X.rowwise() -= X.colwise().mean();
    return X;
  };
  const double arap_error = (centred((*mid)[0]) - centred(half)).rowwise().norm().mean();
  const double linear_error =
      (centred(LinearInterpolants(t.poses, 1)[0]) - centred(half)).rowwise().norm().mean();
  EXPECT_LT(arap_error, 0.5 * linear_error) << arap_error << " vs " << linear_error;
  // B a rigid rotation of A by 90° about z: the interpolant at t = ½ is A rotated by 45°.
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d H =
      Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const MatrixX3d B = t.poses[1] * R.transpose();
  Result<std::vector<MatrixX3d>> r = ArapInterpolants({t.poses[1], B}, t.F, 1);
  ASSERT_TRUE(r.ok());
  MatrixX3d expected = t.poses[1] * H.transpose();
  expected.rowwise() +=
      0.5 * (t.poses[1].colwise().mean() + B.colwise().mean()) - expected.colwise().mean();
  EXPECT_LT(((*r)[0] - expected).cwiseAbs().maxCoeff(), 1e-6);
}

}  // namespace
}  // namespace glass
