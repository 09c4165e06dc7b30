#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "shapes/primitives.h"
#include "solvers/geometry.h"
#include "solvers/sparse_cholesky.h"

namespace glass {
namespace {

// SPD test matrix: cotangent Laplacian of a sphere plus a mass-like diagonal.
Eigen::SparseMatrix<double> SpdMatrix(int n_sphere = 6) {
  const Mesh m = CubeSphereMesh(n_sphere);
  Eigen::SparseMatrix<double> A = CotangentLaplacian(m.V, m.F);
  for (int k = 0; k < A.rows(); ++k) A.coeffRef(k, k) += 0.01;
  A.makeCompressed();
  return A;
}

TEST(SparseCholesky, SolvesMatchDenseForEveryMethodAndOrdering) {
  const Eigen::SparseMatrix<double> A = SpdMatrix();
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(A.rows(), 3);
  const Eigen::MatrixXd ref = Eigen::MatrixXd(A).llt().solve(B);
  for (auto [m, o] : {std::pair{CholeskyMethod::kAuto, CholeskyOrdering::kAmd},
                      {CholeskyMethod::kSimplicial, CholeskyOrdering::kAmd},
                      {CholeskyMethod::kSupernodal, CholeskyOrdering::kAmd},
                      {CholeskyMethod::kSimplicial, CholeskyOrdering::kNestedDissection},
                      {CholeskyMethod::kSupernodal, CholeskyOrdering::kNestedDissection}}) {
    SparseCholesky chol(m, o);
    ASSERT_TRUE(chol.Factorize(A).ok());
    Eigen::MatrixXd X;
    ASSERT_TRUE(chol.Solve(B, &X).ok());
    EXPECT_LT((X - ref).cwiseAbs().maxCoeff(), 1e-10 * ref.cwiseAbs().maxCoeff());
    EXPECT_LT((A * X - B).cwiseAbs().maxCoeff(), 1e-10);
    if (m == CholeskyMethod::kSimplicial) {
      EXPECT_FALSE(chol.is_supernodal());
    }
    if (m == CholeskyMethod::kSupernodal) {
      EXPECT_TRUE(chol.is_supernodal());
    }
  }
}

// The reason local-global factorises with nested dissection: on the long bent tube (110 rings of
// 64) its factor is smaller than AMD's (measured 211k against 252k entries), for the same
// solution.
TEST(SparseCholesky, NestedDissectionFillsLessOnTheLongTube) {
  const Mesh m = BentTubeProblem().mesh;
  Eigen::SparseMatrix<double> A = CotangentLaplacian(m.V, m.F);
  for (int k = 0; k < A.rows(); ++k) A.coeffRef(k, k) += 1e-3;
  A.makeCompressed();
  SparseCholesky amd(CholeskyMethod::kSimplicial, CholeskyOrdering::kAmd),
      nd(CholeskyMethod::kSimplicial, CholeskyOrdering::kNestedDissection);
  ASSERT_TRUE(amd.Factorize(A).ok() && nd.Factorize(A).ok());
  EXPECT_LT(nd.factor_nonzeros(), 0.9 * amd.factor_nonzeros());
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(A.rows(), 3);
  Eigen::MatrixXd Xa, Xn;
  ASSERT_TRUE(amd.Solve(B, &Xa).ok() && nd.Solve(B, &Xn).ok());
  EXPECT_LT((Xa - Xn).cwiseAbs().maxCoeff(), 1e-9 * Xa.cwiseAbs().maxCoeff());
}

TEST(SparseCholesky, UpperTriangleAloneIsEnough) {
  const Eigen::SparseMatrix<double> A = SpdMatrix(4);
  const Eigen::SparseMatrix<double> U = A.triangularView<Eigen::Upper>();
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(A.rows(), 2);
  SparseCholesky full, upper;
  ASSERT_TRUE(full.Factorize(A).ok());
  ASSERT_TRUE(upper.Factorize(U).ok());
  Eigen::MatrixXd X1, X2;
  ASSERT_TRUE(full.Solve(B, &X1).ok());
  ASSERT_TRUE(upper.Solve(B, &X2).ok());
  EXPECT_LT((X1 - X2).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SparseCholesky, RefactorisationReusesSymbolicAnalysis) {
  Eigen::SparseMatrix<double> A = SpdMatrix(4);
  SparseCholesky chol;
  ASSERT_TRUE(chol.Factorize(A).ok());
  for (int k = 0; k < A.nonZeros(); ++k) A.valuePtr()[k] *= 2.0;
  ASSERT_TRUE(chol.Factorize(A).ok());
  EXPECT_EQ(chol.analyze_count(), 1);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(A.rows(), 1);
  Eigen::MatrixXd X;
  ASSERT_TRUE(chol.Solve(B, &X).ok());
  EXPECT_LT((A * X - B).cwiseAbs().maxCoeff(), 1e-10);
  // A different pattern triggers a new analysis.
  Eigen::SparseMatrix<double> D(A.rows(), A.cols());
  D.setIdentity();
  ASSERT_TRUE(chol.Factorize(D).ok());
  EXPECT_EQ(chol.analyze_count(), 2);
}

TEST(SparseCholeskyBadInput, NotPositiveDefiniteIsAStatus) {
  Eigen::SparseMatrix<double> A = SpdMatrix(3);
  A.coeffRef(5, 5) = -1.0;
  SparseCholesky chol;
  const Status s = chol.Factorize(A);
  EXPECT_EQ(s.code(), StatusCode::kNotPositiveDefinite);
  EXPECT_NE(s.message().find("not positive definite"), std::string::npos) << s.message();
  EXPECT_FALSE(chol.factorized());
  Eigen::MatrixXd X;
  EXPECT_FALSE(chol.Solve(Eigen::MatrixXd::Ones(A.rows(), 1), &X).ok());
}

TEST(SparseCholeskyBadInput, SingularLaplacianIsNotPositiveDefinite) {
  const Mesh m = CubeSphereMesh(3);
  SparseCholesky chol;
  EXPECT_EQ(chol.Factorize(CotangentLaplacian(m.V, m.F)).code(), StatusCode::kNotPositiveDefinite);
}

TEST(SparseCholeskyBadInput, NonFiniteEntriesRejected) {
  Eigen::SparseMatrix<double> A = SpdMatrix(3);
  A.coeffRef(2, 2) = NAN;
  SparseCholesky chol;
  const Status s = chol.Factorize(A);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("non-finite"), std::string::npos);
}

TEST(SparseCholeskyBadInput, NonSquareAndWrongRhs) {
  Eigen::SparseMatrix<double> R(3, 4);
  SparseCholesky chol;
  EXPECT_EQ(chol.Factorize(R).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(chol.Factorize(SpdMatrix(3)).ok());
  Eigen::MatrixXd X;
  EXPECT_EQ(chol.Solve(Eigen::MatrixXd::Ones(3, 1), &X).code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace glass
