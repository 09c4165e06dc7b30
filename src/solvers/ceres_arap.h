// ARAP as a Ceres problem: one residual block per directed edge,
//   r_ij = s·√w_ij ((x_i − x_j) − R(q_i)(v_i − v_j))        (3 residuals; blocks x_i, x_j, q_i),
// per-vertex rotations as unit quaternions on Ceres' QuaternionManifold, solved by
// Levenberg–Marquardt. Ceres minimises ½Σ‖r‖², i.e. ½E(X, R) for s = 1, so its minimiser is
// ARAP's. No Ceres type appears in this header.
//
// Constrained form: fixed vertices' position blocks are held constant. Proximal form (the
// projection of projection.h): minimise ‖X − A‖² + μ E(X | V) with one extra residual block x_i −
// a_i per vertex and s = √μ on the edge blocks; the proximity term removes the rigid-motion gauge.
#pragma once

#include <memory>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/arap_energy.h"
#include "solvers/local_global.h"

namespace glass {

struct CeresArapOptions {
  // What Ceres optimises. kJoint: positions and per-vertex rotations (quaternions), one residual
  // block per directed edge (the classic least-squares form; Schur elimination of the rotation
  // blocks). kReduced: positions only, one block per vertex with its one-ring's residuals and the
  // optimal rotation inside (Jacobians include dR/dX), so Gauss–Newton's matrix is that of the
  // reduced energy; always sparse normal Cholesky (no rotation blocks to eliminate), stopped by
  // the exact gradient at gradient_tolerance (convergence.h) as well as by Ceres' own tests.
  enum class Formulation { kJoint, kReduced } formulation = Formulation::kJoint;
  // kReduced: the Jacobian Ceres is given, hence LM's model matrix JᵀJ. kGaussNewton: the ring
  // residuals' derivative; JᵀJ drops Σ r∇²r (the rotations' curvature times the residuals), so
  // LM ends linearly. kProjectedHessian: per one-ring, in residual space, the square root S of the
  // PSD part of the ring's exact reduced Hessian/2 times the local-global Jacobian; because the
  // residual is an eigenvector of that Hessian/2 with eigenvalue 1 (the energy is a squared
  // distance to the ring's rotation orbit), Jᵀr is still the exact gradient/2 and ½‖r‖² the exact
  // ½E, while JᵀJ is the sum of the rings' PSD-projected exact Hessians/2. Near a minimum about
  // half of the rings' rotation-orbit curvatures are slightly negative and clamped, so LM still
  // ends linearly, with fewer iterations than kGaussNewton (README, Performance).
  enum class ReducedModel {
    kGaussNewton,
    kProjectedHessian
  } reduced_model = ReducedModel::kProjectedHessian;
  // Stop once ‖∇F‖ ≤ gradient_tolerance · max(‖∇F(X₀)‖, G) (StopRule::kGradient), ∇F the exact
  // gradient; the warm-up stops there too. kReduced: the only stop besides the cap. kJoint
  // (constrained form): Ceres' relative cost change (function_tolerance) may stop LM first, and
  // a result still above the gradient threshold is then kNoConvergence, with Ceres' message.
  double gradient_tolerance = 1e-8;
  // Jacobians of the edge residuals: hand-written (default, measured faster) or automatic
  // differentiation of the templated functor; both are checked against each other in the tests.
  enum class Jacobian { kAnalytic, kAutodiff } jacobian = Jacobian::kAnalytic;
  // The LM linear solver. kSparseSchur eliminates the 3×3 rotation blocks first — the
  // Schur complement on the positions is then the Gauss–Newton analogue of the reduced ARAP
  // Hessian — and factorises it with SuiteSparse. kSparseNormalCholesky factorises all unknowns
  // at once; kIterativeSchur uses preconditioned CG on the Schur complement.
  // Default kIterativeSchur: fastest on the bent tube (0.44 s against 1.0–1.4 s, same energy;
  // bench_resolution). It always runs single-threaded: with 2 threads Ceres 2.1 twice aborted the
  // process inside it (a garbage parameter state failing its PlusJacobian check, not reproducible
  // on demand).
  enum class Linear {
    kSparseSchur,
    kSparseNormalCholesky,
    kIterativeSchur
  } linear = Linear::kIterativeSchur;
  // kJoint: after each LM step, Ceres' inner iterations re-fit every rotation block with the
  // positions held (the rotations form an independent set): Ruhe & Wedin's Algorithm II, the
  // variable-projection form of LM. Measured on the bent tube from the plain start: no faster
  // than without (README, "Ceres, projection, decimation, transfer"); an option for experiments.
  // inner_iteration_tolerance: Ceres stops using them once one lowers the cost by less than this
  // relative amount (0: always).
  bool inner_iterations = false;
  double inner_iteration_tolerance = 1e-3;
  int max_iterations = 50;           // LM iterations; reaching the cap is kNoConvergence
  double function_tolerance = 1e-8;  // Ceres' relative cost change stop
  // Anderson-accelerated local-global iterations first (at most this many, to the exact-gradient
  // stop at gradient_tolerance, so that LM confirms at its first check). Measured on the bent
  // tube: an LM iteration costs ~0.4 s (the Schur complement on 21k positions is factorised each
  // time) and, being Gauss–Newton on a non-zero-residual problem, gains about as much as one 1 ms
  // local-global step; so the cheap steps do the bulk and LM polishes. 0 disables.
  int local_global_warmup = 1000;
  int threads = 0;  // Ceres threads; 0: all cores

  // max_iterations and local_global_warmup ≥ 0, finite tolerances ≥ 0, threads in [0, 1024].
  Status Validate() const;
};

class CeresArapSolver {
 public:
  // V #V×3 rest, F #F×3, `fixed` vertex indices held at the targets of Solve (may be empty for
  // SolveProximal only).
  static Result<CeresArapSolver> Create(const MatrixX3d& V, const MatrixX3i& F,
                                        const std::vector<int>& fixed,
                                        WeightType weights = WeightType::kCotangentClamped);
  CeresArapSolver(CeresArapSolver&&) noexcept;
  CeresArapSolver& operator=(CeresArapSolver&&) noexcept;
  ~CeresArapSolver();

  // Constrained ARAP: X (#V×3) initial guess in, result out; targets #fixed×3.
  SolveReport Solve(const MatrixX3d& targets, MatrixX3d* X, const CeresArapOptions& options = {});

  // Proximal ARAP: minimises ‖X − anchor‖² + μ E(X | V) over all vertices (fixed ones ignored).
  // X: initial guess in, result out. SolveReport::energy is E(X | V) at the result.
  SolveReport SolveProximal(const MatrixX3d& anchor, double mu, MatrixX3d* X,
                            const CeresArapOptions& options = {});

  const ArapEnergy& energy() const;

 private:
  CeresArapSolver();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// For tests: evaluates the edge residual r = √w ((x_i − x_j) − R(q) v) (q = (w, x, y, z), unit)
// and its Jacobians (3×3, 3×3, 3×4, row-major) with the analytic or the autodiff cost function,
// and runs Ceres' GradientChecker on it (numeric differences on the quaternion manifold).
struct EdgeResidualCheck {
  double residual[3];
  double jacobian_xi[9], jacobian_xj[9], jacobian_q[12];
  // max |J − J_numeric| / max |J| over the tangent-space Jacobians of Ceres' GradientChecker
  double gradient_checker_error = 0;
  bool gradient_checker_ok = false;  // evaluation succeeded and the error is below 1e-7
};
EdgeResidualCheck EvaluateEdgeResidual(bool autodiff, double weight, const double v[3],
                                       const double xi[3], const double xj[3], const double q[4]);

// For tests: the rotations-eliminated block of vertex `vertex` (kReduced) at pose X (#V×3) of
// rest (V, F), its Jacobians checked against central differences (step 1e-6) on every
// position of the block. drop_rotation_derivative leaves dR/dX out of the Jacobian (the
// local-global Jacobian: a negative control the checker must reject).
struct RingResidualCheck {
  double squared_norm = 0;            // Σ‖r_p‖² = vertex i's term of E(X | V)
  double gradient_checker_error = 0;  // max |J − J_numeric| / max |J|
  bool gradient_checker_ok = false;   // evaluation succeeded and the error is below 1e-6
};
RingResidualCheck EvaluateRingResidual(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X,
                                       int vertex, bool drop_rotation_derivative = false);

// For tests: the LM model of vertex `vertex`'s block (kReduced) at pose X, against central
// differences (step 1e-5) of the ring's ½E_i — the gradient from ½‖r‖², the Hessian from the
// exact gradient J_GNᵀr (J_GN the residuals' derivative, checked above). Matrices are over the
// block's 3(d+1) coordinates; errors are Frobenius norms relative to the reference's.
struct RingModelCheck {
  double gradient_error = 1;          // ‖Jᵀr − ∇½E_i‖ / ‖∇½E_i‖
  double hessian_error = 1;           // ‖JᵀJ − ∇²½E_i‖ / ‖∇²½E_i‖
  double min_hessian_eigenvalue = 0;  // of ∇²½E_i (by differences), ÷ its largest |eigenvalue|
  double min_model_eigenvalue = 0;    // of JᵀJ, ÷ the same
};
RingModelCheck EvaluateRingModel(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X,
                                 int vertex, CeresArapOptions::ReducedModel model);

}  // namespace glass
