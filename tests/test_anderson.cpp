#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "solvers/anderson.h"

namespace glass {
namespace {

// A linear contraction u ← M u + c (M symmetric, spectral radius 0.95): its fixed point is
// u* = (I − M)⁻¹ c, which plain iteration approaches by a factor 0.95 per step.
struct LinearMap {
  Eigen::MatrixXd M;
  Eigen::VectorXd c, fixed_point;
};

LinearMap MakeContraction(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  Eigen::MatrixXd A(n, n);
  for (int k = 0; k < A.size(); ++k) A.data()[k] = normal(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ();
  Eigen::VectorXd lambda(n);
  for (int k = 0; k < n; ++k) lambda(k) = -0.95 + 1.9 * k / (n - 1);
  LinearMap m;
  m.M = Q * lambda.asDiagonal() * Q.transpose();
  m.c = Eigen::VectorXd::NullaryExpr(n, [&] { return normal(rng); });
  m.fixed_point = (Eigen::MatrixXd::Identity(n, n) - m.M).partialPivLu().solve(m.c);
  return m;
}

double ErrorAfter(const LinearMap& m, int depth, AndersonLeastSquares method, int steps) {
  AndersonAccelerator anderson(depth, method);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(m.c.size());
  for (int k = 0; k < steps; ++k) {
    const Eigen::VectorXd g = m.M * u + m.c;
    u = depth > 0 ? anderson.Step(u, g) : g;
  }
  return (u - m.fixed_point).norm() / m.fixed_point.norm();
}

// On a linear map of dimension n, Anderson with depth ≥ n is a Krylov method: the fixed point is
// reached after n + 1 steps up to round-off, by both least-squares methods; plain iteration (the
// negative control) is still 0.95^(n+2) ≈ 0.6 away.
TEST(Anderson, BothLeastSquaresMethodsSolveALinearFixedPointInDimensionPlusTwoSteps) {
  const int n = 6;
  const LinearMap m = MakeContraction(n, 3);
  EXPECT_LT(ErrorAfter(m, n, AndersonLeastSquares::kPivotedQr, n + 2), 1e-9);
  EXPECT_LT(ErrorAfter(m, n, AndersonLeastSquares::kNormalEquations, n + 2), 1e-9);
  EXPECT_GT(ErrorAfter(m, 0, AndersonLeastSquares::kPivotedQr, n + 2), 0.1);
}

// While the differences are well conditioned the two methods solve the same least-squares
// problem, so their iterates agree to round-off times the Gram matrix's condition number; the
// ring of columns (depth < steps) drops the same oldest difference the deque drops.
TEST(Anderson, NormalEquationsFollowThePivotedQrIterates) {
  const LinearMap m = MakeContraction(40, 5);
  AndersonAccelerator qr(3, AndersonLeastSquares::kPivotedQr),
      ne(3, AndersonLeastSquares::kNormalEquations);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(40);
  for (int k = 0; k < 8; ++k) {
    const Eigen::VectorXd g = m.M * u + m.c;
    const Eigen::VectorXd a = qr.Step(u, g), b = ne.Step(u, g);
    EXPECT_LT((a - b).norm(), 1e-8 * a.norm()) << "step " << k;
    u = a;
  }
}

// Reset forgets the history: the next step returns the image itself, for both methods.
TEST(Anderson, ResetStartsOverWithThePlainStep) {
  const LinearMap m = MakeContraction(10, 7);
  for (AndersonLeastSquares method :
       {AndersonLeastSquares::kPivotedQr, AndersonLeastSquares::kNormalEquations}) {
    AndersonAccelerator a(4, method);
    Eigen::VectorXd u = Eigen::VectorXd::Zero(10);
    for (int k = 0; k < 3; ++k) u = a.Step(u, m.M * u + m.c);
    a.Reset();
    const Eigen::VectorXd g = m.M * u + m.c;
    EXPECT_EQ(a.Step(u, g), g);
    EXPECT_NE(a.Step(g, m.M * g + m.c), m.M * g + m.c);  // accelerating again
  }
}

}  // namespace
}  // namespace glass
