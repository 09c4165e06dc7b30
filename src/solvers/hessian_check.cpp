#include "solvers/hessian_check.h"

#include <Spectra/SymEigsShiftSolver.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <exception>
#include <string>

#include "solvers/sparse_cholesky.h"

namespace glass {

namespace {

// Spectra's shift-invert operator y = (H − σI)⁻¹x on a CHOLMOD factor (σ below λ_min, so H − σI
// is SPD and Cholesky applies).
class CholmodShiftSolve {
 public:
  using Scalar = double;
  explicit CholmodShiftSolve(const Eigen::SparseMatrix<double>& H) : H_(H) {}
  Eigen::Index rows() const { return H_.rows(); }
  Eigen::Index cols() const { return H_.cols(); }
  void set_shift(double sigma) {
    if (factored_ && sigma == sigma_) return;
    Eigen::SparseMatrix<double> M = H_;
    for (int k = 0; k < M.rows(); ++k) M.coeffRef(k, k) -= sigma;
    status_ = cholesky_.Factorize(M);
    sigma_ = sigma;
    factored_ = status_.ok();
  }
  void perform_op(const double* x_in, double* y_out) const {
    const Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::MatrixXd y;
    if (!factored_ || !cholesky_.Solve(x, &y).ok()) {
      Eigen::Map<Eigen::VectorXd>(y_out, rows()).setConstant(std::nan(""));
      return;
    }
    Eigen::Map<Eigen::VectorXd>(y_out, rows()) = y.col(0);
  }
  const Status& status() const { return status_; }

 private:
  const Eigen::SparseMatrix<double>& H_;
  mutable SparseCholesky cholesky_{CholeskyMethod::kAuto};
  Status status_;
  double sigma_ = 0.0;
  bool factored_ = false;
};

}  // namespace

Result<HessianCheck> CheckHessian(const ArapEnergy& E, const MatrixX3d& X,
                                  const std::vector<int>& free,
                                  const HessianCheckOptions& options) {
  const int n = E.num_vertices();
  if (X.rows() != n) return InvalidArgument("Hessian check: pose and mesh vertex counts differ");
  if (!X.allFinite()) return InvalidArgument("Hessian check: pose has non-finite coordinates");
  if (free.empty()) return InvalidArgument("Hessian check: no free vertex");
  if (options.count < 1) return InvalidArgument("Hessian check: count must be ≥ 1");
  std::vector<int> block(n, -1);
  for (size_t k = 0; k < free.size(); ++k) {
    const int v = free[k];
    if (v < 0 || v >= n || block[v] >= 0)
      return InvalidArgument("Hessian check: free vertex " + std::to_string(v) +
                             " out of range or repeated");
    block[v] = static_cast<int>(k);
  }
  BlockSparseAssembler assembler = E.MakeHessianAssembler(block, static_cast<int>(free.size()));
  E.AssembleHessian(X, {}, &assembler);
  const Eigen::SparseMatrix<double>& H = assembler.matrix();
  const int dofs = static_cast<int>(H.rows());
  const double diag = H.diagonal().cwiseAbs().maxCoeff();

  HessianCheck check;
  SparseCholesky chol(CholeskyMethod::kAuto);
  check.positive_definite = chol.Factorize(H).ok();

  const int count = std::min(options.count, dofs);
  if (dofs <= options.dense_limit || count >= dofs - 1) {
    const Eigen::MatrixXd D(H);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(D, Eigen::EigenvaluesOnly);
    if (es.info() != Eigen::Success)
      return Status(StatusCode::kNumericalError, "Hessian check: dense eigensolver failed");
    for (int k = 0; k < count; ++k) check.smallest.push_back(es.eigenvalues()(k));
  } else {
    // A shift below λ_min: slightly below zero when H is PD, else grown until H − σI factorises.
    double shift = -1e-8 * diag;
    CholmodShiftSolve op(H);
    op.set_shift(shift);
    for (int attempt = 0; !op.status().ok() && attempt < 60; ++attempt) {
      shift *= 4.0;
      op.set_shift(shift);
    }
    if (!op.status().ok())
      return Status(StatusCode::kNumericalError,
                    "Hessian check: no shift below the smallest eigenvalue factorises: " +
                        op.status().message());
    try {
      const int ncv = std::min(dofs, std::max(2 * count + 1, 20));
      Spectra::SymEigsShiftSolver<CholmodShiftSolve> eigs(op, count, ncv, shift);
      eigs.init();
      eigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-10);
      if (eigs.info() != Spectra::CompInfo::Successful)
        return Status(StatusCode::kNumericalError,
                      "Hessian check: Lanczos did not converge to the smallest eigenvalues");
      const Eigen::VectorXd values = eigs.eigenvalues();
      for (int k = 0; k < values.size(); ++k) check.smallest.push_back(values(k));
    } catch (const std::exception& e) {
      return Status(StatusCode::kNumericalError, std::string("Hessian check: ") + e.what());
    }
    std::sort(check.smallest.begin(), check.smallest.end());
  }
  check.relative_smallest = diag > 0 ? check.smallest.front() / diag : check.smallest.front();
  return check;
}

}  // namespace glass
