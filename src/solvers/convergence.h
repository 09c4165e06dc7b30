// When an iterative ARAP solver is done (issue 16): one meaning for local-global, Anderson and
// Newton, first-order optimality measured with the exact gradient; the pre-issue-16 test on the
// relative change of the objective stays available.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "common/enum_names.h"

namespace glass {

enum class StopRule {
  // ‖∇F(X)‖₂ over the free degrees of freedom ≤ tolerance · max(‖∇F(X₀)‖₂, G): F the solver's
  // objective, X₀ the start, G = ArapEnergy::gradient_scale() (the gradient of a strain of 2,
  // so that the test is scale-free and also ends a start that is already at the minimum).
  kGradient,
  // (F_{k−1} − F_k) / F_{k−1} < tolerance: cheap, but a slow linear phase reads as convergence
  // however far the minimum is (README, Solvers).
  kRelativeChange,
};

inline const EnumNames<StopRule>& StopRuleNames() {
  static const EnumNames<StopRule> names = {{"gradient", StopRule::kGradient},
                                            {"change", StopRule::kRelativeChange}};
  return names;
}

// ‖g‖₂ over the rows `free` (vertex indices) of a #V×3 gradient g.
inline double FreeGradientNorm(const Eigen::Matrix<double, Eigen::Dynamic, 3>& g,
                               const std::vector<int>& free) {
  double s = 0.0;
  for (int i : free) s += g.row(i).squaredNorm();
  return std::sqrt(s);
}

// The threshold of StopRule::kGradient: tolerance · max(initial, scale).
inline double GradientThreshold(double tolerance, double initial, double scale) {
  return tolerance * std::max(initial, scale);
}

}  // namespace glass
