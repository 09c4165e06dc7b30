// Local-global ARAP deformation (Sorkine & Alexa 2007) with fixed-vertex constraints: the
// constraint set is factorised once on construction, then any number of solves reuse it.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/arap_energy.h"
#include "solvers/constraints.h"
#include "solvers/sparse_cholesky.h"

namespace glass {

struct LocalGlobalOptions {
  int max_iterations = 20000;  // iteration cap; reaching it is status kNoConvergence
  // Stop when the relative energy change (E_{k−1} − E_k) / E_{k−1} falls below this.
  double tolerance = 1e-6;
  // 0: plain local-global (energy decreases monotonically). m > 0: Anderson acceleration over the
  // last m iterates (Peng et al. 2018), safeguarded: a step that raises E falls back to the plain
  // step, so E still decreases monotonically.
  int anderson_depth = 0;
  bool record_energies = false;  // keep E after every iteration in SolveReport::energies
};

// What a solver did. `status` is not ok when the solve failed or hit its iteration cap (the
// result in X is then the last, best iterate).
struct SolveReport {
  Status status;
  int iterations = 0;
  int inner_iterations = 0;      // Newton: local-global steps taken besides the Newton steps
  double energy = 0.0;           // E(X | V) at the returned X
  double relative_energy = 0.0;  // E / Σ w ‖v_i − v_j‖²
  double seconds = 0.0;
  std::vector<double> energies;  // with record_energies: E before iteration 1, then after each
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
  // One global step: the free positions minimising E for rotations R (constrained positions enter
  // through rhs_constant_). Returns the free positions (#free×3, column-major for CHOLMOD).
  Status GlobalStep(const ArapEnergy::Rotations& R, Eigen::MatrixXd* free);

  std::unique_ptr<ArapEnergy> energy_;
  ConstraintSet cons_;
  Eigen::SparseMatrix<double> A_fc_;  // coupling of free rows to constrained columns
  std::unique_ptr<SparseCholesky> cholesky_;
  Eigen::MatrixXd rhs_constant_;  // −A_fc x_c for the current solve
};

// One-shot: deform (V, F) with vertices `fixed` moved to `targets` (#fixed×3); X (#V×3) holds the
// initial guess (if it has #V rows) and receives the result.
SolveReport ArapDeform(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& fixed,
                       const MatrixX3d& targets, MatrixX3d* X,
                       const LocalGlobalOptions& options = {});

// The iteration shared by every local-global method (plain ARAP here, proximal ARAP in
// projection.h): u ← global_step(rotations of u), Anderson-accelerated when options ask, with
// the objective's monotone decrease as safeguard. objective(v) evaluates the objective at the
// free positions v (and refits the rotations the next global step uses); *energy holds its value
// at *u on entry. Returns true when the relative change fell below options.tolerance; counts
// iterations (and energies, if recorded) into rep, and failures into rep->status.
bool RunLocalGlobalLoop(const std::function<double(const Eigen::MatrixXd&)>& objective,
                        const std::function<Status(Eigen::MatrixXd*)>& global_step,
                        const LocalGlobalOptions& options, Eigen::MatrixXd* u, double* energy,
                        SolveReport* rep);

}  // namespace glass
