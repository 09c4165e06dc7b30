#include "solvers/anderson.h"

#include <Eigen/QR>

namespace glass {

Eigen::VectorXd AndersonAccelerator::Step(const Eigen::Ref<const Eigen::VectorXd>& u,
                                          const Eigen::Ref<const Eigen::VectorXd>& g) {
  if (depth_ <= 0) return g;
  f_ = g - u;
  return method_ == AndersonLeastSquares::kPivotedQr ? StepQr(f_, g) : StepNormalEquations(g);
}

Eigen::VectorXd AndersonAccelerator::StepQr(const Eigen::VectorXd& f,
                                            const Eigen::Ref<const Eigen::VectorXd>& g) {
  if (g_prev_.size() == g.size()) {
    dG_.push_back(g - g_prev_);
    dF_.push_back(f - f_prev_);
    if (static_cast<int>(dG_.size()) > depth_) {
      dG_.pop_front();
      dF_.pop_front();
    }
  }
  g_prev_ = g;
  f_prev_ = f;
  if (dF_.empty()) return g;
  Eigen::MatrixXd DF(f.size(), dF_.size()), DG(f.size(), dG_.size());
  for (size_t c = 0; c < dF_.size(); ++c) {
    DF.col(c) = dF_[c];
    DG.col(c) = dG_[c];
  }
  const Eigen::VectorXd gamma = DF.colPivHouseholderQr().solve(f);
  Eigen::VectorXd next = g - DG * gamma;
  if (!next.allFinite()) return g;
  return next;
}

Eigen::VectorXd AndersonAccelerator::StepNormalEquations(
    const Eigen::Ref<const Eigen::VectorXd>& g) {
  const Eigen::Index n = f_.size();
  int slot = -1;
  if (g_prev_.size() != n) {
    columns_ = 0;  // a first step (or another size): no history
  } else {
    if (ring_dF_.rows() != n || ring_dF_.cols() != depth_) {
      ring_dF_.resize(n, depth_);
      ring_dG_.resize(n, depth_);
      gram_.resize(depth_, depth_);
      pair_.resize(n, 2);
    }
    slot = static_cast<int>(pushed_ % depth_);
    ++pushed_;
    columns_ = std::min(columns_ + 1, depth_);
    ring_dF_.col(slot) = f_ - f_prev_;
    ring_dG_.col(slot) = g - g_prev_;
  }
  g_prev_ = g;
  if (columns_ == 0) {
    f_prev_.swap(f_);
    return g;
  }
  const auto DF = ring_dF_.leftCols(columns_);
  // One pass over the differences for both products: the new column's row of the Gram matrix
  // (the other entries are unchanged) and the right-hand side ΔFᵀ f.
  pair_.col(0) = ring_dF_.col(slot);
  pair_.col(1) = f_;
  const Eigen::MatrixXd products = DF.transpose() * pair_;
  for (int c = 0; c < columns_; ++c) gram_(slot, c) = gram_(c, slot) = products(c, 0);
  f_prev_.swap(f_);
  // Pivoted QR of the small Gram matrix: rank-revealing where differences became collinear.
  const Eigen::VectorXd gamma =
      gram_.topLeftCorner(columns_, columns_).colPivHouseholderQr().solve(products.col(1));
  Eigen::VectorXd next = g - ring_dG_.leftCols(columns_) * gamma;
  if (!next.allFinite()) return g;
  return next;
}

void AndersonAccelerator::Reset() {
  dG_.clear();
  dF_.clear();
  columns_ = 0;
  pushed_ = 0;
  g_prev_.resize(0);
  f_prev_.resize(0);
}

}  // namespace glass
