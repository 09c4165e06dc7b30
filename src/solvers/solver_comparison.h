// Every ARAP solver on one constrained problem, each certified with the exact derivatives (issue
// 16; `glass solvers`, `glass demo`): final energy, gap to the best, exact gradient norm, the
// reduced Hessian's smallest eigenvalues, iterations, time, threads.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/convergence.h"
#include "solvers/hessian_check.h"
#include "solvers/local_global.h"
#include "solvers/projection.h"

namespace glass {

struct SolverRow {
  std::string name;    // "local-global", "anderson", "newton", "ceres-analytic-sparse-schur", …
  SolveReport report;  // status, energy, gradient norms, iterations, seconds
  // (E − E_best) / E_best, E_best over the rows that did not fail (projection rows: by distance,
  // over the rows that projected); NaN for a row without a result (has_result false).
  double gap = 0.0;
  // False for a projection that ended without a feasible shape (X is then W*): it has no gap,
  // distance, μ or Hessian check.
  bool has_result = true;
  int threads = 1;          // threads the solver ran on
  bool hessian_ok = false;  // `hessian` holds a result (else hessian_message says why)
  HessianCheck hessian;
  std::string hessian_message;
  MatrixX3d X;  // the result, #V×3
  // Projection rows only: ‖X − W*‖_F (the projection's objective; gap is then relative to the
  // smallest distance) and the final weight μ of X = argmin ‖X − W*‖² + μE(X | W).
  double distance = 0.0;
  double mu = 0.0;
  // Projection rows with a Hessian check: 2 + μλ_min, the smallest eigenvalue of the proximal
  // Hessian 2I + μ∇²E (hessian.smallest holds ∇²E's); hessian.positive_definite is its sign.
  double proximal_smallest_eigenvalue = 0.0;
};

struct SolverComparisonOptions {
  // Every solver's stop: the exact-gradient rule of convergence.h at this tolerance (Ceres keeps
  // its own LM tests; its row reports the same gradient).
  double tolerance = 1e-8;
  int max_iterations = 20000;  // local-global iterations (Newton: 200 steps; Ceres: 200 LM)
  // Ceres rows: none, its default configuration (analytic Jacobians, iterative Schur, with the
  // local-global warm-up), or all six (analytic and autodiff × three linear solvers).
  enum class Ceres { kNone, kDefault, kAll } ceres = Ceres::kAll;
  bool hessian_check = true;  // the second-order certificate of each result
  int ceres_threads = 1;      // Ceres' threads (its iterative Schur always runs on one)
  // Called after each solver (before the Hessian checks) with its row and the count done out of
  // the total: progress for long comparisons. Empty: silent.
  std::function<void(const SolverRow&, int done, int total)> on_row;
};

// V #V×3 rest, F #F×3, fixed: constrained vertex indices, targets #fixed×3 their positions,
// initial #V×3 the start of every solver. Errors: invalid problems (as the solvers' Create); a
// solver that fails or stops at its cap is a row with that status, not an error.
Result<std::vector<SolverRow>> CompareSolvers(const MatrixX3d& V, const MatrixX3i& F,
                                              const std::vector<int>& fixed,
                                              const MatrixX3d& targets, const MatrixX3d& initial,
                                              const SolverComparisonOptions& options = {});

// The pair form (as glass project): every projection solver (local-global, Newton, Ceres analytic
// and autodiff) projects the candidate W* (#V×3) onto E_rel(· | W) ≤ options.tolerance, W #V×3
// the seed, F #F×3. Per row: report.energy / relative_energy E(X | W); gap by distance; the exact
// gradient of the final proximal objective ‖X − W*‖² + μE(X | W) (its first-order condition) in
// report.gradient_norm, with gradient_scale μG; the Hessian check of ∇²E at X, and
// positive_definite for the proximal Hessian 2I + μ∇²E. An already feasible or rejected
// candidate is an error (nothing to compare). on_row as SolverComparisonOptions::on_row.
Result<std::vector<SolverRow>> CompareProjectionSolvers(
    const MatrixX3d& W, const MatrixX3i& F, const MatrixX3d& candidate,
    const ProjectionOptions& options, bool hessian_check = true,
    const std::function<void(const SolverRow&, int, int)>& on_row = {});

}  // namespace glass
