#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "solvers/rotation.h"
#include "test_util.h"

namespace glass {
namespace {

Eigen::Matrix3d RandomMatrix(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Matrix3d S;
  for (int k = 0; k < 9; ++k) S.data()[k] = n(rng);
  return S;
}

// max tr(Rᵀ S) over rotations, by brute force over a fine sample would be slow; instead check the
// optimality conditions: Rᵀ S symmetric and tr(M)I − M positive semidefinite.
void ExpectOptimal(const Eigen::Matrix3d& R, const Eigen::Matrix3d& S) {
  EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  const Eigen::Matrix3d M = R.transpose() * S;
  EXPECT_LT((M - M.transpose()).norm(), 1e-13 * S.norm());
  Eigen::Matrix3d H = -0.5 * (M + M.transpose());
  H.diagonal().array() += M.trace();
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(H).eigenvalues().minCoeff(),
            -1e-13 * S.norm());
}

TEST(Rotation, SignedSvdReconstructsWithProperRotations) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d S = RandomMatrix(rng);
    const SignedSvd3 s = SignedSvd(S);
    EXPECT_NEAR(s.U.determinant(), 1.0, 1e-13);
    EXPECT_NEAR(s.V.determinant(), 1.0, 1e-13);
    EXPECT_LT((s.U * s.sigma.asDiagonal() * s.V.transpose() - S).norm(), 1e-13 * S.norm());
    EXPECT_GE(s.sigma(0), s.sigma(1));
    EXPECT_GE(s.sigma(1), std::abs(s.sigma(2)));
    EXPECT_EQ(s.sigma(2) < 0, S.determinant() < 0);
  }
}

TEST(Rotation, OptimalRotationIsOptimalAlsoForReflections) {
  std::mt19937 rng(5);
  int reflected = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d S = RandomMatrix(rng);
    reflected += S.determinant() < 0;
    ExpectOptimal(OptimalRotation(S), S);
  }
  EXPECT_GT(reflected, 50);  // the sample really covers det S < 0
}

TEST(Rotation, RecoversExactRotationOfRotatedCovariance) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix3d R = test::RandomRotation(rng);
    Eigen::Matrix3d P = RandomMatrix(rng);
    P = P * P.transpose() + 0.1 * Eigen::Matrix3d::Identity();  // SPD
    EXPECT_LT((OptimalRotation(R * P) - R).norm(), 1e-13);
  }
}

TEST(Rotation, WarmStartGivesTheSameRotationFromAnyGuess) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Matrix3d S = RandomMatrix(rng);
    if (trial % 3 == 0) S.col(2) *= 1e-4;  // near rank 2, like a surface one-ring
    const Eigen::Matrix3d ref = OptimalRotation(S);
    // Near guesses (the local-global case) and arbitrary ones (fallback path).
    const Eigen::Matrix3d near =
        ref * Eigen::AngleAxisd(1e-3, Eigen::Vector3d(1, 2, 3).normalized());
    EXPECT_LT((OptimalRotation(S, near) - ref).norm(), 1e-13) << "trial " << trial;
    EXPECT_LT((OptimalRotation(S, test::RandomRotation(rng)) - ref).norm(), 1e-13)
        << "trial " << trial;
    EXPECT_LT((OptimalRotation(S, Eigen::Matrix3d::Identity()) - ref).norm(), 1e-13);
  }
}

// The batch (SIMD lanes where the CPU has them) promises the scalar function's bits, on every
// path: Newton from near and far guesses, the SVD fallback (far guesses, reflections, S = 0,
// non-finite S), identity seeds, and counts that leave a tail of the lane width.
TEST(Rotation, BatchGivesTheScalarRotationsBitForBit) {
  std::mt19937 rng(17);
  for (int count : {1, 3, 4, 7, 8, 9, 17, 64, 1000}) {
    std::vector<Eigen::Matrix3d> S(count), guess(count), R(count), R0(count);
    for (int k = 0; k < count; ++k) {
      S[k] = RandomMatrix(rng);
      if (k % 3 == 0) S[k].col(2) *= 1e-4;  // near rank 2
      if (k % 11 == 5) S[k].setZero();
      if (k % 13 == 7) S[k](1, 2) = std::numeric_limits<double>::quiet_NaN();
      const Eigen::Matrix3d ref = OptimalRotation(S[k]);
      guess[k] =
          k % 4 == 1
              ? test::RandomRotation(rng)
              : Eigen::Matrix3d(
                    ref * Eigen::AngleAxisd(1e-3 * (k % 5), Eigen::Vector3d(1, 2, 3).normalized()));
    }
    OptimalRotations(count, S.data(), guess.data(), R.data());
    OptimalRotations(count, S.data(), nullptr, R0.data());
    for (int k = 0; k < count; ++k) {
      const Eigen::Matrix3d one = OptimalRotation(S[k], guess[k]);
      const Eigen::Matrix3d id = OptimalRotation(S[k], Eigen::Matrix3d::Identity());
      EXPECT_EQ(std::memcmp(one.data(), R[k].data(), sizeof(one)), 0) << count << " " << k;
      EXPECT_EQ(std::memcmp(id.data(), R0[k].data(), sizeof(id)), 0) << count << " " << k;
    }
    if (count >= 8) EXPECT_TRUE(R[7].hasNaN());  // S_7 is non-finite: so is its rotation
    // In place (the warm start of local-global): guess and result share storage.
    OptimalRotations(count, S.data(), guess.data(), guess.data());
    for (int k = 0; k < count; ++k)
      EXPECT_EQ(std::memcmp(guess[k].data(), R[k].data(), sizeof(R[k])), 0) << count << " " << k;
  }
}

TEST(Rotation, ZeroMatrixGivesARotation) {
  const Eigen::Matrix3d R = OptimalRotation(Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Identity());
  EXPECT_NEAR(R.determinant(), 1.0, 1e-15);
}

}  // namespace
}  // namespace glass
