#include "solvers/anderson.h"

#include <Eigen/QR>

namespace glass {

Eigen::VectorXd AndersonAccelerator::Step(const Eigen::VectorXd& u, const Eigen::VectorXd& g) {
  const Eigen::VectorXd f = g - u;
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
  if (dF_.empty() || depth_ <= 0) return g;
  Eigen::MatrixXd DF(f.size(), dF_.size()), DG(f.size(), dG_.size());
  for (size_t c = 0; c < dF_.size(); ++c) {
    DF.col(c) = dF_[c];
    DG.col(c) = dG_[c];
  }
  const Eigen::VectorXd gamma = DF.colPivHouseholderQr().solve(f);
  Eigen::VectorXd next = g - DG * gamma;
  return next.allFinite() ? next : g;
}

void AndersonAccelerator::Reset() {
  dG_.clear();
  dF_.clear();
  g_prev_.resize(0);
  f_prev_.resize(0);
}

}  // namespace glass
