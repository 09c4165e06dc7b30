// Local-global ARAP deformation (Sorkine & Alexa 2007) with fixed-vertex constraints: the
// constraint set is factorised once on construction, then any number of solves reuse it.
#pragma once

#include <algorithm>
#include <functional>
#include <memory>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/anderson.h"
#include "solvers/arap_energy.h"
#include "solvers/constraints.h"
#include "solvers/convergence.h"
#include "solvers/sparse_cholesky.h"

namespace glass {

struct LocalGlobalOptions {
  int max_iterations = 20000;  // iteration cap; reaching it is status kNoConvergence
  // When to stop (convergence.h): by default once the exact gradient over the free vertices is
  // below tolerance · max(‖∇E(X₀)‖, G); kRelativeChange: once (E_{k−1} − E_k) / E_{k−1} <
  // tolerance.
  StopRule stop = StopRule::kGradient;
  double tolerance = 1e-6;
  // 0: plain local-global (energy decreases monotonically). m > 0: Anderson acceleration over the
  // last m iterates (Peng et al. 2018).
  int anderson_depth = 0;
  // How each Anderson step solves its least-squares problem (anderson.h): the normal equations
  // with an incrementally updated Gram matrix, O(n m) per step, or the pivoted QR, O(n m²).
  AndersonLeastSquares anderson_least_squares = AndersonLeastSquares::kNormalEquations;
  // Anderson's safeguard: an accelerated point that does not lower the objective is replaced by
  // the plain step and the history restarts, so E decreases monotonically. Off only to show what
  // it prevents (tests).
  bool anderson_safeguard = true;
  bool record_energies = false;  // keep E after every iteration in SolveReport::energies

  static constexpr int kMaxAndersonDepth = 100;  // its history is #V×3 × depth doubles
  // max_iterations ≥ 0, a finite tolerance ≥ 0 (0: run to the cap), anderson_depth in [0,
  // kMaxAndersonDepth].
  Status Validate() const;
};

// What a solver did. `status` is not ok when the solve failed or hit its iteration cap (the
// result in X is then the last, best iterate).
struct SolveReport {
  Status status;
  int iterations = 0;
  int inner_iterations = 0;      // Newton: local-global steps taken besides the Newton steps
  double energy = 0.0;           // E(X | V) at the returned X
  double relative_energy = 0.0;  // E / Σ w ‖v_i − v_j‖²
  // The exact gradient of the solver's objective (E, or the proximal sum) over the free degrees
  // of freedom, 2-norm: at the start, at the result, and the scale G of convergence.h. Filled by
  // every solver whatever its stop rule.
  double initial_gradient_norm = 0.0;
  double gradient_norm = 0.0;
  double gradient_scale = 0.0;
  double seconds = 0.0;
  std::vector<double> energies;  // with record_energies: E before iteration 1, then after each
  // gradient_norm / max(initial_gradient_norm, gradient_scale): what StopRule::kGradient compares
  // with its tolerance.
  double relative_gradient() const {
    const double d = std::max(initial_gradient_norm, gradient_scale);
    return d > 0 ? gradient_norm / d : gradient_norm;
  }
};

class LocalGlobalSolver {
 public:
  // Precomputes weights and factorises the global step for vertices `fixed` (indices into V).
  // V #V×3 rest, F #F×3. A connected component without a fixed vertex gets its first vertex
  // pinned where the initial guess puts it (the energy is translation invariant, so this fixes
  // the gauge without changing the minimum). Fails on bad indices or a non-SPD system (e.g.
  // negative raw cotangent weights).
  static Result<LocalGlobalSolver> Create(const MatrixX3d& V, const MatrixX3i& F,
                                          const std::vector<int>& fixed,
                                          WeightType weights = WeightType::kCotangentClamped);

  // Deforms: X (#V×3) holds the initial guess on entry and the result on return; `targets`
  // (#fixed×3) are the positions of the fixed vertices, in the order given to Create.
  //
  // initial_rotations (#V, optional): instead of starting from X's own rotations, the first global
  // step uses these (e.g. rotations propagated from a coarser mesh), which replaces X's free part.
  SolveReport Solve(const MatrixX3d& targets, MatrixX3d* X, const LocalGlobalOptions& options = {},
                    const ArapEnergy::Rotations* initial_rotations = nullptr);

  const ArapEnergy& energy() const { return *energy_; }
  const ConstraintSet& constraints() const { return cons_; }

 private:
  LocalGlobalSolver() = default;
  // The global step's right-hand side for rotations R: rhs_constant_ + b(R) on the free rows
  // (#free×3). The exact gradient on the free rows at free positions u whose fitted rotations
  // are R is then 2(A_ff u − rhs): the gradient test costs one sparse product.
  void GlobalRhs(const ArapEnergy::Rotations& R, Eigen::MatrixXd* rhs) const;
  // GlobalRhs(R) into rhs, and the exact gradient norm 2‖A_ff u − rhs‖ at free positions u
  // (#free×3) whose fitted rotations are R, in one pass.
  double RhsAndGradientNorm(const ArapEnergy::Rotations& R, const Eigen::MatrixXd& u,
                            Eigen::MatrixXd* rhs);
  // One global step: the free positions minimising E for rotations R (constrained positions enter
  // through rhs_constant_). Returns the free positions (#free×3, column-major for CHOLMOD). `rhs`,
  // if given, is GlobalRhs(R), already computed.
  Status GlobalStep(const ArapEnergy::Rotations& R, Eigen::MatrixXd* free,
                    const Eigen::MatrixXd* rhs = nullptr);

  std::unique_ptr<ArapEnergy> energy_;
  ConstraintSet cons_;
  // The global-step matrix on the free vertices, by rows (the gradient test's product).
  Eigen::SparseMatrix<double, Eigen::RowMajor> A_ff_rows_;
  Eigen::SparseMatrix<double> A_fc_;  // coupling of free rows to constrained columns
  std::unique_ptr<SparseCholesky> cholesky_;
  Eigen::MatrixXd rhs_constant_;  // −A_fc x_c for the current solve
  Eigen::MatrixXd residual_;      // A_ff u − rhs of the latest gradient test (#free×3)
};

// One-shot: deform (V, F) with vertices `fixed` moved to `targets` (#fixed×3); X (#V×3) holds the
// initial guess (if it has #V rows) and receives the result.
SolveReport ArapDeform(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& fixed,
                       const MatrixX3d& targets, MatrixX3d* X,
                       const LocalGlobalOptions& options = {});

// The iteration shared by every local-global method (plain ARAP here, proximal ARAP in
// projection.h): u ← global_step(rotations of u), Anderson-accelerated when options ask, with
// the objective's monotone decrease as safeguard. objective(v, with_value) refits the rotations
// at the free positions v (those the next global step uses) and, when with_value, returns the
// objective there (else it may return 0: the loop asks for values only where it uses them, see
// LocalGlobalNeedsValues). *energy holds the objective at *u on entry, and on return when values
// were needed (otherwise the caller evaluates it at *u, whose rotations are the latest objective
// call's). gradient_norm(v), called right after objective(v, ·), returns the exact gradient norm
// of the objective at v over the free dofs; StopRule::kGradient needs it (with scale G), the
// relative-change rule takes an empty function. Returns true when the stop rule held; counts
// iterations (and energies, if recorded) into rep, the gradient norms too, failures (a
// non-finite objective or gradient) into rep->status.
bool RunLocalGlobalLoop(const std::function<double(const Eigen::MatrixXd&, bool)>& objective,
                        const std::function<Status(Eigen::MatrixXd*)>& global_step,
                        const std::function<double(const Eigen::MatrixXd&)>& gradient_norm,
                        double gradient_scale, const LocalGlobalOptions& options,
                        Eigen::MatrixXd* u, double* energy, SolveReport* rep);

// Whether RunLocalGlobalLoop needs the objective's value every iteration: for Anderson's
// safeguard, the relative-change rule or recorded energies. Plain local-global with the gradient
// rule needs only the rotations (the gradient test) and the value at the end.
bool LocalGlobalNeedsValues(const LocalGlobalOptions& options);

}  // namespace glass
