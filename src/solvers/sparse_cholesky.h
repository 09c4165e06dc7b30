// Sparse Cholesky factorisation of symmetric positive definite matrices (CHOLMOD behind a small
// interface: no CHOLMOD type appears here).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

#include "common/status.h"

namespace glass {

enum class CholeskyMethod {
  kAuto,        // CHOLMOD's choice by the factor's flops per nonzero: simplicial when sparse
  kSimplicial,  // up-looking LDLᵀ: best for small or very sparse factors (fast 3-column solves)
  kSupernodal,  // BLAS-3 supernodes: best for large factors with big dense blocks
};

// The fill-reducing ordering of the symbolic analysis.
enum class CholeskyOrdering {
  kAmd,               // approximate minimum degree (CHOLMOD's default choice here)
  kNestedDissection,  // METIS nested dissection: a slower analysis, less fill on long meshes
                      // (bent tube: 211k factor entries against AMD's 252k, 3-column solves
                      // 15% faster; bench_solvers CholeskySolve3)
};

class SparseCholesky {
 public:
  explicit SparseCholesky(CholeskyMethod method = CholeskyMethod::kAuto,
                          CholeskyOrdering ordering = CholeskyOrdering::kAmd);
  ~SparseCholesky();
  SparseCholesky(SparseCholesky&&) noexcept;
  SparseCholesky& operator=(SparseCholesky&&) noexcept;
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;

  // Factorises A (n×n, symmetric; only its upper triangle is read, so a full symmetric matrix or
  // its upper part may be passed). The symbolic analysis (fill-reducing ordering) is computed on
  // the first call and reused while the sparsity pattern stays the same. Fails with
  // kInvalidArgument on a non-square matrix or non-finite values, kNotPositiveDefinite (naming the
  // failing column) when A is not SPD.
  Status Factorize(const Eigen::SparseMatrix<double>& A);

  // X = A⁻¹ B for B n×k (any k). Requires a successful Factorize.
  Status Solve(const Eigen::MatrixXd& B, Eigen::MatrixXd* X);

  int rows() const;
  bool factorized() const;
  bool is_supernodal() const;  // the method actually used by the last factorisation
  long long factor_nonzeros() const;
  int analyze_count() const;  // symbolic analyses done so far (1 while the pattern is reused)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace glass
