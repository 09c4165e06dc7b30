// Second-order certificate of an ARAP solve (issue 16): is the exact Hessian, restricted to the
// free vertices, positive definite at the result, and what are its smallest eigenvalues. A first-
// order stop (convergence.h) cannot tell a minimum from a saddle; this can.
#pragma once

#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/arap_energy.h"

namespace glass {

struct HessianCheckOptions {
  int count = 3;  // smallest eigenvalues computed
  // Problems up to this many free dofs use a dense symmetric eigensolver (exact, all values);
  // larger ones Spectra's shift-invert Lanczos on a CHOLMOD factor of H − σI, σ below λ_min.
  int dense_limit = 600;
};

struct HessianCheck {
  // A Cholesky factorisation of the reduced Hessian succeeded (numerically positive definite).
  bool positive_definite = false;
  // The `count` smallest eigenvalues, ascending (fewer if there are fewer dofs), in the energy's
  // units per squared length; a minimum has all ≥ 0, a saddle a negative one.
  std::vector<double> smallest;
  // The smallest eigenvalue over the largest diagonal entry: scale-free, ≲ 1e-12 in magnitude is
  // round-off of a zero eigenvalue (a rigid motion left free).
  double relative_smallest = 0.0;
};

// E: the energy (rest pose and weights); X #V×3 the pose checked; free: the vertices whose dofs
// are varied (ascending or not, no repeats), e.g. ConstraintSet::free. Errors: bad indices, no
// free vertex, non-finite X, an eigensolver that does not converge.
Result<HessianCheck> CheckHessian(const ArapEnergy& E, const MatrixX3d& X,
                                  const std::vector<int>& free,
                                  const HessianCheckOptions& options = {});

}  // namespace glass
