// Anderson acceleration of a fixed-point iteration u ← G(u) (Walker & Ni 2011; for geometry
// solvers Peng et al. 2018): the next iterate combines the last m images so that the combined
// residual G(u) − u is least-squares minimal. Callers safeguard it (glass: fall back to G(u) when
// the energy rises, then Reset).
#pragma once

#include <Eigen/Core>
#include <deque>

namespace glass {

// How the m-column least-squares problem min_γ ‖f − ΔF γ‖ of every step is solved.
enum class AndersonLeastSquares {
  // Column-pivoted Householder QR of the n×m differences, rebuilt every step: O(n m²). The
  // projection's method (every augmentation result was measured with its iterates).
  kPivotedQr,
  // The m×m normal equations ΔFᵀΔF γ = ΔFᵀ f, the Gram matrix updated by one row per step (the
  // differences kept in a ring of columns): O(n m) per step. Squares the condition number, which
  // the caller's energy safeguard absorbs; measured faster on the tube at every depth
  // (bench_solvers AndersonDepth).
  kNormalEquations,
};

class AndersonAccelerator {
 public:
  explicit AndersonAccelerator(int depth,
                               AndersonLeastSquares method = AndersonLeastSquares::kPivotedQr)
      : depth_(depth), method_(method) {}
  // u: the current iterate, g = G(u) its image (same size). Returns the accelerated next iterate
  // (g itself until two iterates are known, or when the combination is not finite).
  Eigen::VectorXd Step(const Eigen::Ref<const Eigen::VectorXd>& u,
                       const Eigen::Ref<const Eigen::VectorXd>& g);
  void Reset();

 private:
  Eigen::VectorXd StepQr(const Eigen::VectorXd& f, const Eigen::Ref<const Eigen::VectorXd>& g);
  // Uses f_ (the residual g − u of this step).
  Eigen::VectorXd StepNormalEquations(const Eigen::Ref<const Eigen::VectorXd>& g);

  int depth_;
  AndersonLeastSquares method_;
  std::deque<Eigen::VectorXd> dG_, dF_;  // kPivotedQr: differences of images and of residuals
  // kNormalEquations: the same differences as columns of a ring (slot k % depth for the k-th),
  // and their Gram matrix ΔFᵀΔF over the first `columns_` slots.
  Eigen::MatrixXd ring_dG_, ring_dF_, gram_;
  Eigen::MatrixXd pair_;  // n×2: the new difference and f, for one product with ΔFᵀ
  int columns_ = 0;
  long long pushed_ = 0;
  Eigen::VectorXd f_;  // this step's residual g − u
  Eigen::VectorXd g_prev_, f_prev_;
};

}  // namespace glass
