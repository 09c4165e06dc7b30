// Orientation of accepted shapes (augment/orientation.h): the Kabsch turn onto a landmark, the
// ARAP energy it leaves unchanged, and the farthest-from-the-set choice with its ties.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/QR>

#include "augment/orientation.h"
#include "eval/metrics.h"
#include "solvers/arap_energy.h"
#include "test_util.h"

namespace glass {
namespace {

// A bent tube (asymmetric: no rotation maps it onto itself) and its faces.
MatrixX3d BentTube(double angle, MatrixX3i* F) { return test::BentTubePoses({angle}, 12, 8, F)[0]; }

// X turned by Q about the origin and moved by t.
MatrixX3d Moved(const MatrixX3d& X, const Eigen::Matrix3d& Q, const Eigen::RowVector3d& t) {
  return (X * Q.transpose()).rowwise() + t;
}

TEST(RotateOnto, RecoversARandomRotationAndKeepsTheCentroid) {
  MatrixX3i F;
  const MatrixX3d X = BentTube(0.7, &F);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Matrix3d Q = test::RandomRotation(rng);
    const MatrixX3d target = Moved(X, Q, Eigen::RowVector3d(0.3, -2.0, 1.5));
    const MatrixX3d Y = RotateOnto(X, target);
    // Y is the target up to a translation, and has X's centroid.
    const Eigen::RowVector3d shift = target.colwise().mean() - Y.colwise().mean();
    EXPECT_LT((Y.rowwise() + shift - target).cwiseAbs().maxCoeff(), 1e-12) << trial;
    EXPECT_LT((Y.colwise().mean() - X.colwise().mean()).norm(), 1e-12) << trial;
  }
}

TEST(RotateOnto, TurnsAMirrorImageByAProperRotationOnly) {
  MatrixX3i F;
  const MatrixX3d X = BentTube(0.7, &F);
  MatrixX3d mirror = X;
  mirror.col(0) *= -1;  // a reflection no rotation reaches
  const MatrixX3d Y = RotateOnto(X, mirror);
  // Y = c + Q(X − c) for a proper rotation Q: recover it by least squares and check det +1.
  const MatrixX3d Xc = X.rowwise() - X.colwise().mean(), Yc = Y.rowwise() - Y.colwise().mean();
  const Eigen::Matrix3d Qt = Xc.colPivHouseholderQr().solve(Yc);
  EXPECT_NEAR(Qt.determinant(), 1.0, 1e-9);
  EXPECT_LT((Qt * Qt.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_GT((Yc - (mirror.rowwise() - mirror.colwise().mean())).norm(), 1e-2);
}

TEST(RotateOnto, LeavesTheArapEnergyUnchanged) {
  MatrixX3i F;
  const MatrixX3d W = BentTube(0.4, &F), X = BentTube(0.9, &F);
  std::mt19937 rng(11);
  const MatrixX3d target = Moved(W, test::RandomRotation(rng), Eigen::RowVector3d(1, 2, 3));
  const ArapEnergy energy(W, F);
  const double before = energy.RelativeValue(X),
               after = energy.RelativeValue(RotateOnto(X, target));
  EXPECT_GT(before, 1e-4);  // a real deformation, not a copy
  EXPECT_NEAR(after, before, 1e-12 * before);
}

TEST(OrientFarthest, TurnsOntoTheLandmarkWhoseOrientationTheSetLacks) {
  MatrixX3i F;
  const MatrixX3d X = BentTube(0.7, &F);
  std::mt19937 rng(2);
  const Eigen::Matrix3d Q = test::RandomRotation(rng);
  const MatrixX3d L0 = BentTube(0.5, &F), L1 = Moved(BentTube(0.5, &F), Q, {4, 0, 0});
  // The set holds X as it is and turned onto L0, not onto L1.
  const std::vector<MatrixX3d> set = NormalizeEach({X, RotateOnto(X, L0)});
  const Oriented o = OrientFarthest(X, {L0, L1}, set);
  EXPECT_EQ(o.landmark, 1);
  EXPECT_LT((o.shape - RotateOnto(X, L1)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(o.distance, NearestDistances(NormalizeEach({o.shape}), set)[0], 1e-15);
  EXPECT_GT(o.distance, 0.01);
}

TEST(OrientFarthest, KeepsTheShapeOnTiesAndWithAnEmptySet) {
  MatrixX3i F;
  const MatrixX3d X = BentTube(0.7, &F);
  std::mt19937 rng(3);
  const MatrixX3d L = Moved(BentTube(0.5, &F), test::RandomRotation(rng), {0, 1, 0});
  // Both orientations already in the set: 0 = 0, the shape stays as it is.
  const Oriented tie = OrientFarthest(X, {L}, NormalizeEach({X, RotateOnto(X, L)}));
  EXPECT_EQ(tie.landmark, -1);
  EXPECT_EQ(tie.distance, 0.0);
  EXPECT_EQ(tie.shape, X);
  const Oriented none = OrientFarthest(X, {L}, {});
  EXPECT_EQ(none.landmark, -1);
  EXPECT_EQ(none.shape, X);
  // Only the turned orientation in the set: the shape as it is is the farther one.
  const Oriented kept = OrientFarthest(X, {L}, NormalizeEach({RotateOnto(X, L)}));
  EXPECT_EQ(kept.landmark, -1);
  EXPECT_GT(kept.distance, 0.01);
}

}  // namespace
}  // namespace glass
