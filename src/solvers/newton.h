// Newton's method on the exact ARAP Hessian (per-vertex PSD projection, backtracking line search)
// for the constrained problems the local-global solver handles: few iterations to the minimum, so
// it validates local-global and, later, the Ceres solvers.
#pragma once

#include <memory>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/arap_energy.h"
#include "solvers/constraints.h"
#include "solvers/local_global.h"
#include "solvers/sparse_cholesky.h"

namespace glass {

struct NewtonOptions {
  int max_iterations = 200;  // reaching it is status kNoConvergence
  // Stop when the relative energy change of a step falls below this, or the step's predicted
  // decrease −gᵀd/2 falls below tolerance·E (whichever first).
  double tolerance = 1e-6;
  // Which Hessian each step factorises. kAdaptive (default): the per-vertex PSD projection until a
  // full step is accepted, then the exact Hessian wherever it is positive definite (quadratic
  // convergence at the minimum, where projection alone converges only linearly), with the
  // projection as fallback. kProjected / kExact: always that one (kExact shifted if indefinite).
  enum class Hessian { kAdaptive, kProjected, kExact } hessian = Hessian::kAdaptive;
  // At most this many Anderson-accelerated local-global iterations run first (to relative change
  // 1e-4): cheap steps (~1 ms on 7k vertices) that remove the large rotations which make the
  // early Newton Hessians indefinite. 0 disables the warm-up.
  int local_global_warmup = 100;
  bool record_energies = false;
};

class NewtonSolver {
 public:
  // As LocalGlobalSolver::Create: V #V×3 rest, F #F×3, `fixed` constrained vertex indices.
  static Result<NewtonSolver> Create(const MatrixX3d& V, const MatrixX3i& F,
                                     const std::vector<int>& fixed,
                                     WeightType weights = WeightType::kCotangentClamped);

  // X (#V×3): initial guess in, result out; targets #fixed×3.
  SolveReport Solve(const MatrixX3d& targets, MatrixX3d* X, const NewtonOptions& options = {});

  const ArapEnergy& energy() const { return *energy_; }

 private:
  NewtonSolver() = default;
  std::unique_ptr<ArapEnergy> energy_;
  ConstraintSet cons_;
  std::unique_ptr<BlockSparseAssembler> assembler_;  // Hessian on the free vertices
  std::unique_ptr<SparseCholesky> cholesky_;
  std::unique_ptr<LocalGlobalSolver> warmup_;  // built on first use
  MatrixX3i F_;
  WeightType weights_ = WeightType::kCotangentClamped;
};

}  // namespace glass
