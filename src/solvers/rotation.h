// Optimal rotations of 3×3 cross-covariance matrices (the local step of ARAP).
#pragma once

#include <Eigen/Core>

namespace glass {

// Signed SVD S = U diag(σ) Vᵀ with U, V proper rotations (det = +1) and σ₁ ≥ σ₂ ≥ |σ₃|, where
// σ₃ < 0 exactly when det S < 0. Then R = U Vᵀ is the rotation maximising tr(Rᵀ S), and
// max tr(Rᵀ S) = σ₁ + σ₂ + σ₃.
struct SignedSvd3 {
  Eigen::Matrix3d U;
  Eigen::Matrix3d V;
  Eigen::Vector3d sigma;
};
SignedSvd3 SignedSvd(const Eigen::Matrix3d& S);

// The rotation R (det +1) maximising tr(Rᵀ S), i.e. minimising Σ_j w_j ‖x_j − R v_j‖² for
// S = Σ_j w_j x_j v_jᵀ (reflection-safe polar decomposition): R = U Vᵀ of the signed SVD. Two-sided
// Jacobi SVD: accurate to rounding also for the near-rank-2 S of surface one-rings, where the
// polar Newton iteration needs many steps (measured slower: 260 vs 130 ns per matrix).
// A non-finite S gives a matrix of NaN.
Eigen::Matrix3d OptimalRotation(const Eigen::Matrix3d& S);

// The same rotation, found by Newton's method on R ↦ tr(Rᵀ S) started from `guess` (a rotation):
// each step solves (tr M·I − sym M) ω = axial(M − Mᵀ), M = Rᵀ S, whose matrix has eigenvalues
// σ_a + σ_b near the maximum, so it stays well conditioned on the near-rank-2 S of surface
// one-rings. From the previous iteration's rotation (local-global, Newton) it converges in one or
// two steps; the final iterate is accepted only where that matrix is positive definite, which
// identifies the global maximiser (at most one negative signed singular value, the smallest).
// Falls back to the SVD otherwise, so the result is always the optimal rotation.
Eigen::Matrix3d OptimalRotation(const Eigen::Matrix3d& S, const Eigen::Matrix3d& guess);

// R[k] = OptimalRotation(S[k], guess[k]) for k < count, bit for bit, four at a time with AVX2
// where the CPU has it (the same IEEE operations in the same order, lane by lane). guess may be
// nullptr (identity seeds) or equal R (warm start in place); S and R must not overlap.
void OptimalRotations(int count, const Eigen::Matrix3d* S, const Eigen::Matrix3d* guess,
                      Eigen::Matrix3d* R);

}  // namespace glass
