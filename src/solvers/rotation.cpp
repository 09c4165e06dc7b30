#include "solvers/rotation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace glass {

SignedSvd3 SignedSvd(const Eigen::Matrix3d& S) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  SignedSvd3 r{svd.matrixU(), svd.matrixV(), svd.singularValues()};
  if (r.U.determinant() < 0) {
    r.U.col(2) *= -1.0;
    r.sigma(2) *= -1.0;
  }
  if (r.V.determinant() < 0) {
    r.V.col(2) *= -1.0;
    r.sigma(2) *= -1.0;
  }
  return r;
}

Eigen::Matrix3d OptimalRotation(const Eigen::Matrix3d& S) {
  // Non-finite S (a non-finite pose): NaN, so that the energy and everything after say so (the
  // SVD of such S is not even deterministic).
  if (!S.allFinite()) return Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const SignedSvd3 svd = SignedSvd(S);
  return svd.U * svd.V.transpose();
}

namespace {

// One Newton step of OptimalRotation(S, guess), written once for a scalar lane (double) and for
// four lanes (AVX2 vectors) so that both compute bit-identical results: the same IEEE operations
// in the same order, no fused multiply-add. The order of every sum is the one Eigen's fixed-size
// expressions use in the default (SSE2) build, so the rotations are also those of the Eigen
// expressions this code replaced (checked on 2·10⁶ matrices when it was written). Matrices are
// column-major arrays of 9 (Eigen's layout), entry (r, c) at [r + 3c].
template <class T>
inline void NewtonQuantities(const T* R, const T* S, T* w, T* h00, T* m2, T* det, T* step2) {
  T M[9];  // Rᵀ S
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r)
      M[r + 3 * c] =
          (R[3 * r] * S[3 * c] + R[1 + 3 * r] * S[1 + 3 * c]) + R[2 + 3 * r] * S[2 + 3 * c];
  const T a0 = M[2 + 3 * 1] - M[1 + 3 * 2], a1 = M[0 + 3 * 2] - M[2 + 3 * 0],
          a2 = M[1 + 3 * 0] - M[0 + 3 * 1];
  const T tr = M[0] + (M[4] + M[8]);
  // H = tr M·I − sym M.
  T H[9];
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) H[r + 3 * c] = -0.5 * (M[r + 3 * c] + M[c + 3 * r]);
  H[0] = H[0] + tr;
  H[4] = H[4] + tr;
  H[8] = H[8] + tr;
  *h00 = H[0];
  *m2 = H[0] * H[4] - H[3] * H[1];
  // Positive definiteness by leading minors; the cofactors give the inverse (H is symmetric,
  // so its cofactor matrix is too).
  const T c00 = H[4] * H[8] - H[7] * H[5];
  const T c01 = H[7] * H[2] - H[1] * H[8];
  const T c02 = H[1] * H[5] - H[4] * H[2];
  *det = (H[0] * c00 + H[3] * c01) + H[6] * c02;
  const T c11 = H[0] * H[8] - H[6] * H[2];
  const T c12 = H[3] * H[2] - H[0] * H[5];
  const T c22 = *m2;
  w[0] = ((c00 * a0 + c01 * a1) + c02 * a2) / *det;
  w[1] = ((c01 * a0 + c11 * a1) + c12 * a2) / *det;
  w[2] = ((c02 * a0 + c12 * a1) + c22 * a2) / *det;
  *step2 = (w[0] * w[0] + w[1] * w[1]) + w[2] * w[2];
}

// R ← R · Q(ω), Q the rotation of the Cayley-like quaternion (1, ω/2), normalised: it agrees
// with exp([ω]×) to second order, which keeps Newton's convergence quadratic without
// trigonometry.
template <class T>
inline void ApplySmallRotation(const T* w, T* R) {
  const T x = 0.5 * w[0], y = 0.5 * w[1], z = 0.5 * w[2];
  const T s = 2.0 / (((1.0 + x * x) + y * y) + z * z);
  T Q[9];
  Q[0] = 1.0 - s * (y * y + z * z);
  Q[3] = s * (x * y - z);
  Q[6] = s * (x * z + y);
  Q[1] = s * (x * y + z);
  Q[4] = 1.0 - s * (x * x + z * z);
  Q[7] = s * (y * z - x);
  Q[2] = s * (x * z - y);
  Q[5] = s * (y * z + x);
  Q[8] = 1.0 - s * (x * x + y * y);
  T P[9];
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 2; ++r)
      P[r + 3 * c] = (R[r] * Q[3 * c] + R[r + 3] * Q[1 + 3 * c]) + R[r + 6] * Q[2 + 3 * c];
    P[2 + 3 * c] = R[2] * Q[3 * c] + (R[5] * Q[1 + 3 * c] + R[8] * Q[2 + 3 * c]);
  }
  for (int k = 0; k < 9; ++k) R[k] = P[k];
}

// Σ_k |S_k| (the scale of the positive-definiteness tests).
template <class T>
inline void AbsSum(const T* a, T* sum) {
  *sum = (((a[0] + a[2]) + (a[4] + a[6])) + ((a[1] + a[3]) + (a[5] + a[7]))) + a[8];
}

constexpr int kMaxNewtonSteps = 8;

#if defined(__GNUC__) && defined(__x86_64__)
#define GLASS_ROTATION_SIMD 1
typedef double Lanes4 __attribute__((vector_size(32)));
typedef long long Mask4 __attribute__((vector_size(32)));
typedef double Lanes8 __attribute__((vector_size(64)));
typedef long long Mask8 __attribute__((vector_size(64)));

// L OptimalRotation(S[k], guess[k]) at once, lane k of each vector holding matrix k. Returns the
// lanes (bit k) that leave the Newton path (not positive definite, no convergence in
// kMaxNewtonSteps, S = 0 or non-finite): their out[k] is not written, the caller takes the SVD
// there, as the scalar function does (outside this wider-ISA code, so that the SVD is the
// scalar build's too, NaN handling included).
template <class Lanes, class Mask, int L>
inline __attribute__((always_inline)) int OptimalRotationsLanes(const Eigen::Matrix3d* S,
                                                                const Eigen::Matrix3d* guess,
                                                                Eigen::Matrix3d* out) {
  Lanes s[9], R[9], abs[9];
  for (int k = 0; k < 9; ++k)
    for (int l = 0; l < L; ++l) {
      s[k][l] = S[l].data()[k];
      R[k][l] = guess ? guess[l].data()[k] : (k % 4 == 0 ? 1.0 : 0.0);
    }
  for (int k = 0; k < 9; ++k) abs[k] = (Lanes)((Mask)s[k] & 0x7fffffffffffffffLL);  // |x|
  Lanes scale;
  AbsSum<Lanes>(abs, &scale);
  const Lanes tiny = 1e-12 * scale;
  const Lanes tiny2 = tiny * tiny, tiny3 = tiny2 * tiny;
  Mask active = scale > 0.0;  // lanes still on the Newton path
  Mask svd = ~active;         // lanes that take the SVD
  for (int it = 0; it < kMaxNewtonSteps; ++it) {
    bool any = false;
    for (int l = 0; l < L; ++l) any |= active[l] != 0;
    if (!any) break;
    Lanes w[3], h00, m2, det, step2;
    NewtonQuantities<Lanes>(R, s, w, &h00, &m2, &det, &step2);
    const Mask pd = (h00 > tiny) & (m2 > tiny2) & (det > tiny3);
    svd |= active & ~pd;
    active &= pd;
    active &= ~(step2 < 1e-30);  // converged at this iterate
    Lanes next[9];
    for (int k = 0; k < 9; ++k) next[k] = R[k];
    ApplySmallRotation<Lanes>(w, next);
    for (int k = 0; k < 9; ++k) R[k] = active ? next[k] : R[k];
    active &= ~(step2 < 1e-18);  // quadratic convergence: the remaining error is ~1e-18
  }
  svd |= active;  // no convergence within kMaxNewtonSteps
  int fallback = 0;
  for (int l = 0; l < L; ++l) {
    if (svd[l]) {
      fallback |= 1 << l;
      continue;
    }
    for (int k = 0; k < 9; ++k) out[l].data()[k] = R[k][l];
  }
  return fallback;
}

__attribute__((target("avx2"))) int OptimalRotations4(const Eigen::Matrix3d* S,
                                                      const Eigen::Matrix3d* guess,
                                                      Eigen::Matrix3d* out) {
  return OptimalRotationsLanes<Lanes4, Mask4, 4>(S, guess, out);
}

__attribute__((target("avx512f"))) int OptimalRotations8(const Eigen::Matrix3d* S,
                                                         const Eigen::Matrix3d* guess,
                                                         Eigen::Matrix3d* out) {
  return OptimalRotationsLanes<Lanes8, Mask8, 8>(S, guess, out);
}

// 8 (AVX-512), 4 (AVX2) or 1: the widest lane group this CPU runs.
int SimdLanes() {
  static const int lanes = __builtin_cpu_supports("avx512f") ? 8
                           : __builtin_cpu_supports("avx2")  ? 4
                                                             : 1;
  return lanes;
}
#endif

}  // namespace

Eigen::Matrix3d OptimalRotation(const Eigen::Matrix3d& S, const Eigen::Matrix3d& guess) {
  Eigen::Matrix3d R = guess;
  double abs[9];
  for (int k = 0; k < 9; ++k) abs[k] = std::abs(S(k));
  double scale;
  AbsSum<double>(abs, &scale);
  if (!(scale > 0)) return OptimalRotation(S);
  const double tiny = 1e-12 * scale;
  const double tiny2 = tiny * tiny, tiny3 = tiny2 * tiny;
  for (int it = 0; it < kMaxNewtonSteps; ++it) {
    double w[3], h00, m2, det, step2;
    NewtonQuantities<double>(R.data(), S.data(), w, &h00, &m2, &det, &step2);
    if (!(h00 > tiny && m2 > tiny2 && det > tiny3)) break;
    if (step2 < 1e-30) return R;  // converged at this iterate (checked PD above)
    ApplySmallRotation<double>(w, R.data());
    // Quadratic convergence: after a step of 1e-9 the remaining error is ~1e-18.
    if (step2 < 1e-18) return R;
  }
  return OptimalRotation(S);
}

void OptimalRotations(int count, const Eigen::Matrix3d* S, const Eigen::Matrix3d* guess,
                      Eigen::Matrix3d* R) {
  int k = 0;
#ifdef GLASS_ROTATION_SIMD
  const int lanes = SimdLanes();
  auto svd = [&](int first, int fallback) {
    for (int l = 0; fallback; ++l, fallback >>= 1)
      if (fallback & 1) R[first + l] = OptimalRotation(S[first + l]);
  };
  if (lanes == 8)
    for (; k + 8 <= count; k += 8)
      svd(k, OptimalRotations8(S + k, guess ? guess + k : nullptr, R + k));
  if (lanes >= 4)
    for (; k + 4 <= count; k += 4)
      svd(k, OptimalRotations4(S + k, guess ? guess + k : nullptr, R + k));
#endif
  for (; k < count; ++k)
    R[k] = OptimalRotation(S[k], guess ? guess[k] : Eigen::Matrix3d::Identity());
}

}  // namespace glass
