// Anderson acceleration of a fixed-point iteration u ← G(u) (Walker & Ni 2011; for geometry
// solvers Peng et al. 2018): the next iterate combines the last m images so that the combined
// residual G(u) − u is least-squares minimal. Callers safeguard it (glass: fall back to G(u) when
// the energy rises, then Reset).
#pragma once

#include <Eigen/Core>
#include <deque>

namespace glass {

class AndersonAccelerator {
 public:
  explicit AndersonAccelerator(int depth) : depth_(depth) {}
  // u: the current iterate, g = G(u) its image (same size). Returns the accelerated next iterate
  // (g itself until two iterates are known, or when the combination is not finite).
  Eigen::VectorXd Step(const Eigen::VectorXd& u, const Eigen::VectorXd& g);
  void Reset();

 private:
  int depth_;
  std::deque<Eigen::VectorXd> dG_, dF_;  // differences of images and of residuals
  Eigen::VectorXd g_prev_, f_prev_;
};

}  // namespace glass
