// Newton's method on the exact ARAP Hessian for the constrained problems the local-global solver
// handles: quadratic convergence to the minimum, so it validates local-global and, later, the
// Ceres solvers.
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
  int max_iterations = 100;  // Newton steps; reaching the cap is status kNoConvergence
  // When to stop (convergence.h). kGradient (default): the exact gradient of the objective over
  // the free dofs ≤ tolerance · max(‖∇F(X₀)‖, G); Newton converges quadratically, so a tight
  // tolerance costs a step or two. kRelativeChange: a step's relative energy change, or its
  // predicted decrease −gᵀd/2 relative to E, below tolerance.
  StopRule stop = StopRule::kGradient;
  double tolerance = 1e-8;
  // Which matrix a step factorises.
  //  kHybrid (default): the exact Hessian wherever it is positive definite; where it is not
  //    (far from the minimum: buckling, large rotations) a burst of Anderson-accelerated
  //    local-global steps, a monotone descent, moves on instead, and only if local-global has
  //    converged there does a step use the per-vertex PSD-modified Hessian (`psd`). Exact
  //    Newton near the minimum converges quadratically; PSD-modified Newton only linearly, and
  //    far from the minimum it crawls on twisting problems (measured: 60 steps for 8% of the
  //    energy gap on the 1.5k-vertex twisted sphere, where local-global closes it).
  //  kProjected: always the PSD-modified Hessian (classic projected Newton).
  //  kExact: always the exact Hessian, shifted (H + μI) until positive definite.
  enum class Hessian { kHybrid, kProjected, kExact } hessian = Hessian::kHybrid;
  PsdMode psd = PsdMode::kAbs;  // the PSD modification of kProjected and the hybrid's fallback
  // Anderson-accelerated local-global iterations before the first Newton step (to a relative
  // change of 1e-4) and per burst where the Hessian is indefinite (kHybrid); 0: none.
  int local_global_burst = 100;
  bool record_energies = false;  // SolveReport::energies after every step or burst

  // max_iterations ≥ 0, a finite tolerance ≥ 0 (0: run to the cap), local_global_burst ≥ 0.
  Status Validate() const;
};

class NewtonSolver {
 public:
  // As LocalGlobalSolver::Create: V #V×3 rest, F #F×3, `fixed` constrained vertex indices.
  static Result<NewtonSolver> Create(const MatrixX3d& V, const MatrixX3i& F,
                                     const std::vector<int>& fixed,
                                     WeightType weights = WeightType::kCotangentClamped);

  // X (#V×3): initial guess in, result out; targets #fixed×3. SolveReport::iterations counts
  // Newton steps; local-global steps are in SolveReport::inner_iterations.
  SolveReport Solve(const MatrixX3d& targets, MatrixX3d* X, const NewtonOptions& options = {});

  // The same Newton iteration on E(X) + λ‖X − C‖² over the free vertices (λ > 0, C #V×3): the
  // projection's inner problem (paper Sec. 3.3, ‖X − W*‖² + μE with λ = 1/μ). Its Hessian is
  // ∇²E + 2λI, PD for any λ > 0 wherever ∇²E ⪰ −2λI; no local-global bursts (local-global does
  // not know the proximity term), so options.hessian kHybrid means exact where PD, else the
  // PSD-modified Hessian. SolveReport::energy is E(X), not the sum.
  SolveReport SolveProximal(const MatrixX3d& targets, const MatrixX3d& C, double lambda,
                            MatrixX3d* X, const NewtonOptions& options = {});

  const ArapEnergy& energy() const { return *energy_; }

 private:
  NewtonSolver() = default;
  // Assembles the Hessian at X (`mode`), adds 2λI, and factorises it; with shift_until_pd, adds
  // μI with growing μ until the factorisation succeeds.
  Status FactorHessian(const MatrixX3d& X, PsdMode mode, bool shift_until_pd, double lambda);
  SolveReport Run(const MatrixX3d& targets, const MatrixX3d* C, double lambda, MatrixX3d* X,
                  const NewtonOptions& options);

  std::unique_ptr<ArapEnergy> energy_;
  ConstraintSet cons_;
  std::unique_ptr<BlockSparseAssembler> assembler_;  // Hessian on the free vertices
  std::unique_ptr<SparseCholesky> cholesky_;
  // Same constraints, for the bursts; absent without fixed vertices (its global step would be
  // singular), where only SolveProximal applies.
  std::unique_ptr<LocalGlobalSolver> local_global_;
};

}  // namespace glass
