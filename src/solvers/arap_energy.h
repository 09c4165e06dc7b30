// The exact As-Rigid-As-Possible energy (Sorkine & Alexa 2007), its gradient and its exact Hessian.
//
//   E(X | V) = Σ_i Σ_{j∈N(i)} w_ij ‖(x_i − x_j) − R_i (v_i − v_j)‖²,
//
// with R_i the rotation maximising tr(R_iᵀ S_i), S_i = Σ_j w_ij (x_i − x_j)(v_i − v_j)ᵀ
// (reflection-safe polar decomposition). Every directed edge counts once, so an undirected edge
// appears in both of its endpoints' sums. The relative energy E / Σ_i Σ_j w_ij ‖v_i − v_j‖² is
// scale-free: every threshold in glass (δ, projection tolerances) refers to it.
//
// Degrees of freedom: a pose X is #V×3; gradients have the same layout, and Hessians are 3#V×3#V
// with dof index 3i + c (vertex-major, i.e. X flattened row by row).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "common/mesh.h"
#include "solvers/block_sparse.h"
#include "solvers/geometry.h"

namespace glass {

// How per-vertex Hessian terms (vertex i and its one-ring) are made PSD before summing.
enum class PsdMode {
  kNone,   // the exact, possibly indefinite, Hessian
  kClamp,  // nearest PSD matrix: negative eigenvalues set to 0 (the projection)
  kAbs,    // negative eigenvalues replaced by their absolute values (faster Newton far from
           // the minimum, where clamping leaves the model too flat along compressive modes)
};

struct ArapHessianOptions {
  PsdMode psd = PsdMode::kNone;  // per-vertex PSD modification; the sum is then PSD too
};

class ArapEnergy {
 public:
  using Rotations = std::vector<Eigen::Matrix3d>;

  ArapEnergy() = default;
  // V #V×3 rest positions, F #F×3 faces (shared by every pose evaluated against V).
  ArapEnergy(const MatrixX3d& V, const MatrixX3i& F,
             WeightType weights = WeightType::kCotangentClamped);

  int num_vertices() const { return topo_.num_vertices; }
  const MatrixX3d& rest() const { return V_; }
  const MeshTopology& topology() const { return topo_; }
  const EdgeWeightMatrix& weights() const { return W_; }
  // Σ_i Σ_j w_ij ‖v_i − v_j‖², the normaliser of the relative energy.
  double rest_norm() const { return rest_norm_; }
  // G = rest_norm / ‖V − v̄‖_F, the gradient's natural scale: under a uniform strain X = (1+ε)V,
  // E = ε² rest_norm and ⟨∇E, V − v̄⟩ = 2ε rest_norm, so ‖∇E‖ ≥ 2εG. A gradient of t·G is that
  // of a strain of about t/2 (the scale of the solvers' gradient stop, convergence.h).
  double gradient_scale() const { return gradient_scale_; }

  // Optimal rotations R_i of pose X (#V×3), one per vertex. With warm_start, R must hold #V
  // rotations (e.g. of a nearby pose) that seed the Newton iteration of OptimalRotation; else the
  // seed is the identity. The result does not depend on the seed (see rotation.h).
  void FitRotations(const MatrixX3d& X, Rotations* R, bool warm_start = false) const;
  // E(X | V) for given rotations (the energy itself when R = FitRotations(X)).
  double EnergyWithRotations(const MatrixX3d& X, const Rotations& R) const;
  // E(X | V); the fitted rotations are returned in R if given (warm_start as in FitRotations).
  double Value(const MatrixX3d& X, Rotations* R = nullptr, bool warm_start = false) const;
  double RelativeValue(const MatrixX3d& X) const { return Value(X) / rest_norm_; }

  // ∇E at X into grad (#V×3); returns E(X). By the envelope theorem the gradient does not involve
  // dR/dX: ∂E/∂x_k = 2 Σ_j [(w_kj + w_jk)(x_k − x_j) − (w_kj R_k + w_jk R_j)(v_k − v_j)].
  // `fitted`, if given, holds FitRotations(X) (e.g. from Value(X, &R)) and saves refitting them.
  double Gradient(const MatrixX3d& X, MatrixX3d* grad, const Rotations* fitted = nullptr) const;

  // The exact Hessian of E at X (3#V×3#V, symmetric, full pattern), rotations eliminated:
  //   ∇²E = 2 Σ_i Σ_j w_ij D_ijᵀD_ij − 2 Σ_i Σ_{a<b} (σ_a + σ_b)⁻¹ g_ab g_abᵀ,
  // with D_ij x = x_i − x_j (⊗I₃), S_i = U diag(σ) Vᵀ its signed SVD, T_ab = u_a v_bᵀ − u_b v_aᵀ
  // and g_ab = ∇_X ⟨T_ab, S_i(X)⟩: the second term is the derivative of R_i with respect to X.
  // At the rest pose this is the ARAPReg closed form TIMES 2: ∇²E(V) = 2 (L − B C⁻¹ Bᵀ), with
  // L = ∇²(Σ_i Σ_j w_ij ‖x_i − x_j‖²)/2, B the cross-product coupling and C the rotation block.
  // PSD at the rest pose; a minimum at X has ∇²E(X) ⪰ 0. Where σ_a + σ_b = 0 (a rank-deficient
  // or reflected one-ring) E is not twice differentiable; the sum is floored at 1e-12·|σ₁|.
  Eigen::SparseMatrix<double> Hessian(const MatrixX3d& X,
                                      const ArapHessianOptions& options = {}) const;

  // Assembler for Hessians restricted to a subset of vertices: block_of_vertex[v] is v's block
  // (0..num_blocks-1) or -1 for a vertex whose dofs are eliminated. Build once per subset.
  BlockSparseAssembler MakeHessianAssembler(const std::vector<int>& block_of_vertex,
                                            int num_blocks) const;
  // Fills `assembler` (from MakeHessianAssembler) with the Hessian at X.
  void AssembleHessian(const MatrixX3d& X, const ArapHessianOptions& options,
                       BlockSparseAssembler* assembler) const;

  // Per directed edge, in one-ring (CSR) order of `topology()`: slot k of vertex i is neighbour
  // j = ring[k], with w_ij = slot_weight(k), w_ji = slot_weight_reverse(k), v_i − v_j =
  // slot_rest(k).
  const std::vector<double>& slot_weight() const { return slot_w_; }
  const std::vector<double>& slot_weight_reverse() const { return slot_wr_; }
  const MatrixX3d& slot_rest() const { return slot_v_; }
  // #V×3: row i is Σ_j w_ij (v_i − v_j), constant per rest pose (the R_i term of the global step).
  const MatrixX3d& ring_rest_sum() const { return ring_sum_; }

  // The global step's right-hand side at vertex i for rotations R (#V):
  // b_i = Σ_j (w_ij R_i + w_ji R_j)(v_i − v_j), so that ∂E/∂x_i = 2[Σ_j (w_ij + w_ji)(x_i − x_j) −
  // b_i].
  Eigen::Vector3d GlobalStepRhs(const Rotations& R, int i) const {
    Eigen::Vector3d b = R[i] * ring_sum_.row(i).transpose();
    for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k)
      b.noalias() += slot_wr_[k] * (R[topo_.ring[k]] * slot_v_.row(k).transpose());
    return b;
  }

 private:
  // S_q = Σ_j w_ij (x_i − x_j)(v_i − v_j)ᵀ for the count vertices i = first + q.
  void BlockCovariances(const MatrixX3d& X, int first, int count, Eigen::Matrix3d* S) const;

  MatrixX3d V_;
  MeshTopology topo_;
  EdgeWeightMatrix W_;
  std::vector<double> slot_w_, slot_wr_;
  MatrixX3d slot_v_;  // 2#E×3
  MatrixX3d ring_sum_;
  double rest_norm_ = 0.0;
  double gradient_scale_ = 0.0;
};

// One-shot: E(X | V) and the relative energy with default (clamped cotangent) weights.
// V, X #V×3 rest and deformed positions, F #F×3.
double ArapEnergyValue(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X,
                       double* relative = nullptr,
                       WeightType weights = WeightType::kCotangentClamped);

// The GLASS authors' projection energy (their release, ../shared/reference.md; paper Sec. 3.3
// (iii)):
//   E_paper(X | V) = (1/#V) Σ_i Σ_j w_ij ‖s(x_i − x_j) − R_i s(v_i − v_j)‖²,
// mean-value weights w (computed on the scaled rest), s = 1/(V's bounding-box diagonal) applied to
// both poses (one similarity: a uniformly scaled X is not free). Their thresholds (τ 1e-5…1e-4,
// reject 1e-3) are in these units. It depends on the resolution: under a uniform strain it is
// E_rel · PaperEnergyFactor-¹, and that factor grows with the edge length. V, X #V×3, F #F×3.
double PaperArapEnergy(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X);
// (1/#V) Σ_i Σ_j w_ij ‖s(v_i − v_j)‖² with the weights and scale of PaperArapEnergy: the paper's
// energy of a uniform strain ε is ε² times this, glass's relative energy is ε², so a paper
// threshold t corresponds to the relative energy t / PaperEnergyScale(V, F).
double PaperEnergyScale(const MatrixX3d& V, const MatrixX3i& F);

}  // namespace glass
