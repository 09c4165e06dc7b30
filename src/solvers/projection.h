// ARAP projection (GLASS Sec. 3.3 (iii)): given a seed W (rest) and a perturbed candidate W*, the
// shape NEAREST to W* whose relative ARAP energy with respect to W is at most τ:
//
//   X(μ) = argmin_X ‖X − W*‖² + μ E(X | W),   μ ≥ 0 chosen by a 1-D search so E_rel(X(μ)) = τ,
//
// and X = W* when W* already satisfies E_rel(W* | W) ≤ τ. E_rel(X(μ)) decreases monotonically
// from E_rel(W*) at μ = 0 to 0 at μ → ∞ (a rigid copy of W), so the root is unique. Descending E
// from W* "until below τ" instead would, with a fast solver, collapse every candidate onto a rigid
// copy of W and erase the novelty the augmentation is for. The proximity term also fixes the
// rigid-motion gauge (the problem is strictly convex in translations): no drift, no singular
// systems.
#pragma once

#include <memory>
#include <string>

#include "common/enum_names.h"
#include "common/mesh.h"
#include "common/status.h"
#include "solvers/geometry.h"

namespace glass {

enum class ProjectionSolver {
  kNewton,       // Newton on 2I + μ∇²E (exact where PD, else |λ|-modified per vertex)
  kLocalGlobal,  // (I + 2μL) X = W* + μ b(R), Anderson-accelerated: the default, measured fastest
  kCeres,  // Ceres LM: proximity residuals and √μ-scaled ARAP edge residuals in one problem
};
// local-global, newton, ceres.
const EnumNames<ProjectionSolver>& ProjectionSolverNames();
Result<ProjectionSolver> ProjectionSolverFromName(
    const std::string& name);  // newton|local-global|ceres
const char* ProjectionSolverName(ProjectionSolver s);

struct ProjectionOptions {
  double tolerance = 1e-5;         // τ on the relative energy (the paper's 1e-5)
  double reject_threshold = 1e-3;  // candidates with E_rel(W*) above this are rejected (authors')
  // Stop the μ search once τ(1 − relative_accuracy) ≤ E_rel ≤ τ.
  double relative_accuracy = 1e-3;
  ProjectionSolver solver = ProjectionSolver::kLocalGlobal;
  bool ceres_autodiff = false;  // kCeres: autodiff instead of analytic edge Jacobians
  WeightType weights = WeightType::kCotangentClamped;
  int max_search_steps = 60;  // μ evaluations (bracketing + secant)
  // kLocalGlobal: iterations of one inner solve (SolveForWeight) at most; its stop is a relative
  // change of 1e-12.
  int inner_max_iterations = 5000;
  // kLocalGlobal: an inner solve that reaches inner_max_iterations goes on with Newton's
  // proximal solve from its last iterate (local-global converges linearly and stalls on
  // candidates far from the seed; Newton's end game is quadratic). Off: such a solve is
  // kNoConvergence with its last iterate (a fit that only needs a few warm-started steps).
  bool newton_fallback = true;
};

enum class ProjectionOutcome {
  kProjected,        // X is the nearest shape with E_rel = τ
  kAlreadyFeasible,  // E_rel(W*) ≤ τ: X = W*
  kRejected,         // E_rel(W*) > reject_threshold: nothing computed, X = W*
  kFailed,           // a solver failed; `status` says why
};
const char* ProjectionOutcomeName(ProjectionOutcome o);

struct ProjectionReport {
  ProjectionOutcome outcome = ProjectionOutcome::kFailed;
  // Not ok for kFailed; kNoConvergence with kProjected when the μ search stopped before
  // relative_accuracy (X is then the best feasible iterate found).
  Status status;
  double energy_before = 0.0;        // E_rel(W* | W)
  double energy_after = 0.0;         // E_rel(X | W)
  double distance_to_candidate = 0;  // ‖X − W*‖_F
  double distance_seed = 0;          // ‖W − W*‖_F, for comparison
  double mu = 0.0;                   // the final weight μ
  int search_steps = 0;              // μ evaluations
  int solver_iterations = 0;         // inner iterations summed over the search
  double seconds = 0.0;
};

// Precomputes everything that depends on the seed W (#V×3) and faces F (#F×3) only; Project may
// then be called for many candidates of that seed.
class ArapProjector {
 public:
  static Result<ArapProjector> Create(const MatrixX3d& W, const MatrixX3i& F,
                                      const ProjectionOptions& options = {});
  ArapProjector(ArapProjector&&) noexcept;
  ArapProjector& operator=(ArapProjector&&) noexcept;
  ~ArapProjector();

  // candidate W* #V×3; X receives the projection (#V×3).
  ProjectionReport Project(const MatrixX3d& candidate, MatrixX3d* X);

  // The inner problem for one μ: X (initial guess in, minimiser out) of ‖X − W*‖² + μE(X | W).
  // Returns E_rel at the result; iterations are added to *iterations if given.
  Result<double> SolveForWeight(const MatrixX3d& candidate, double mu, MatrixX3d* X,
                                int* iterations = nullptr);

 private:
  ArapProjector();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One-shot: project `candidate` onto the τ-sublevel set of E(· | W).
ProjectionReport ProjectShape(const MatrixX3d& W, const MatrixX3i& F, const MatrixX3d& candidate,
                              MatrixX3d* X, const ProjectionOptions& options = {});

}  // namespace glass
