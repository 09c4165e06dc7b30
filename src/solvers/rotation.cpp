#include "solvers/rotation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>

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
  const SignedSvd3 svd = SignedSvd(S);
  return svd.U * svd.V.transpose();
}

namespace {

// Rotation from the Cayley-like quaternion (1, ω/2), normalised: agrees with exp([ω]×) to second
// order, which keeps Newton's convergence quadratic without trigonometry.
inline Eigen::Matrix3d SmallRotation(const Eigen::Vector3d& w) {
  const double x = 0.5 * w(0), y = 0.5 * w(1), z = 0.5 * w(2);
  const double s = 2.0 / (1.0 + x * x + y * y + z * z);
  Eigen::Matrix3d R;
  R << 1 - s * (y * y + z * z), s * (x * y - z), s * (x * z + y),  //
      s * (x * y + z), 1 - s * (x * x + z * z), s * (y * z - x),   //
      s * (x * z - y), s * (y * z + x), 1 - s * (x * x + y * y);
  return R;
}

}  // namespace

Eigen::Matrix3d OptimalRotation(const Eigen::Matrix3d& S, const Eigen::Matrix3d& guess) {
  Eigen::Matrix3d R = guess;
  const double scale = S.cwiseAbs().sum();
  if (!(scale > 0)) return OptimalRotation(S);
  for (int it = 0; it < 8; ++it) {
    const Eigen::Matrix3d M = R.transpose() * S;
    const Eigen::Vector3d a(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
    const double tr = M.trace();
    Eigen::Matrix3d H = -0.5 * (M + M.transpose());
    H.diagonal().array() += tr;
    // Positive definiteness by leading minors; the cofactors give the inverse.
    const double m2 = H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0);
    const double c00 = H(1, 1) * H(2, 2) - H(1, 2) * H(2, 1);
    const double c01 = H(1, 2) * H(2, 0) - H(1, 0) * H(2, 2);
    const double c02 = H(1, 0) * H(2, 1) - H(1, 1) * H(2, 0);
    const double det = H(0, 0) * c00 + H(0, 1) * c01 + H(0, 2) * c02;
    const double tiny = 1e-12 * scale;
    if (!(H(0, 0) > tiny && m2 > tiny * tiny && det > tiny * tiny * tiny)) break;
    const double c11 = H(0, 0) * H(2, 2) - H(0, 2) * H(2, 0);
    const double c12 = H(0, 1) * H(2, 0) - H(0, 0) * H(2, 1);
    const double c22 = m2;
    // H is symmetric, so its cofactor matrix is too.
    const Eigen::Vector3d w =
        Eigen::Vector3d(c00 * a(0) + c01 * a(1) + c02 * a(2), c01 * a(0) + c11 * a(1) + c12 * a(2),
                        c02 * a(0) + c12 * a(1) + c22 * a(2)) /
        det;
    const double step2 = w.squaredNorm();
    if (step2 < 1e-30) return R;  // converged at this iterate (checked PD above)
    R = R * SmallRotation(w);
    // Quadratic convergence: after a step of 1e-9 the remaining error is ~1e-18.
    if (step2 < 1e-18) return R;
  }
  return OptimalRotation(S);
}

}  // namespace glass
