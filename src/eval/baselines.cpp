#include "eval/baselines.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <Eigen/Sparse>
#include <cmath>

#include "solvers/arap_energy.h"
#include "solvers/geometry.h"
#include "solvers/sparse_cholesky.h"

namespace glass {

std::vector<InterpolationSample> InterpolationSamples(int landmarks, int count) {
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < landmarks; ++i)
    for (int j = i + 1; j < landmarks; ++j) pairs.emplace_back(i, j);
  std::vector<InterpolationSample> out;
  if (pairs.empty()) return out;
  const int P = static_cast<int>(pairs.size());
  for (int p = 0; p < P; ++p) {
    const int n = count / P + (p < count % P ? 1 : 0);
    for (int k = 1; k <= n; ++k)
      out.push_back({pairs[p].first, pairs[p].second, static_cast<double>(k) / (n + 1)});
  }
  return out;
}

std::vector<MatrixX3d> LinearInterpolants(const std::vector<MatrixX3d>& landmarks, int count) {
  std::vector<MatrixX3d> out;
  for (const InterpolationSample& s :
       InterpolationSamples(static_cast<int>(landmarks.size()), count))
    out.push_back((1 - s.t) * landmarks[s.a] + s.t * landmarks[s.b]);
  return out;
}

Result<std::vector<MatrixX3d>> EnergyInterpolants(const std::vector<MatrixX3d>& landmarks,
                                                  const MatrixX3i& F, int count) {
  std::vector<ArapEnergy> energy;
  for (const MatrixX3d& L : landmarks) energy.emplace_back(L, F);
  std::vector<MatrixX3d> out;
  const std::vector<InterpolationSample> samples =
      InterpolationSamples(static_cast<int>(landmarks.size()), count);
  std::vector<Eigen::SparseMatrix<double>> laplacian;
  for (const ArapEnergy& e : energy)
    laplacian.push_back(WeightedLaplacian(e.topology(), e.weights()));
  SparseCholesky chol;  // one factorisation per sample: the weights depend on t
  for (const InterpolationSample& s : samples) {
    const ArapEnergy &ea = energy[s.a], &eb = energy[s.b];
    const double wa = 1 - s.t, wb = s.t;
    // ∂(w_a E_a + w_b E_b)/∂X = 2[2(w_a L_a + w_b L_b)X − w_a b_a − w_b b_b] for fixed rotations;
    // a tiny proximal term μ‖X − X₀‖² fixes the translation gauge without moving the minimiser
    // measurably.
    Eigen::SparseMatrix<double> A = 2.0 * (wa * laplacian[s.a] + wb * laplacian[s.b]);
    const double mu = 1e-10 * A.diagonal().maxCoeff();
    Eigen::SparseMatrix<double> I(A.rows(), A.cols());
    I.setIdentity();
    A += mu * I;
    GLASS_RETURN_IF_ERROR(chol.Factorize(A));
    const MatrixX3d X0 = (1 - s.t) * landmarks[s.a] + s.t * landmarks[s.b];
    MatrixX3d X = X0;
    ArapEnergy::Rotations Ra, Rb;
    double previous = wa * ea.Value(X) + wb * eb.Value(X);
    for (int it = 0; it < 200; ++it) {
      ea.FitRotations(X, &Ra, it > 0);
      eb.FitRotations(X, &Rb, it > 0);
      Eigen::MatrixXd rhs(X.rows(), 3);
      for (int i = 0; i < X.rows(); ++i)
        rhs.row(i) = (wa * ea.GlobalStepRhs(Ra, i) + wb * eb.GlobalStepRhs(Rb, i)).transpose() +
                     mu * X0.row(i);
      Eigen::MatrixXd next;
      GLASS_RETURN_IF_ERROR(chol.Solve(rhs, &next));
      X = next;
      const double e = wa * ea.Value(X) + wb * eb.Value(X);
      if (!std::isfinite(e))
        return Status(StatusCode::kNumericalError, "energy interpolation: non-finite energy");
      const bool done = previous > 0 && (previous - e) / previous < 1e-6;
      previous = e;
      if (done) break;
    }
    out.push_back(X);
  }
  return out;
}

namespace {

// Edge frame [e1, e2, n/√|n|] of face f (the normal scaled like the edges, Sumner–Popović).
Eigen::Matrix3d Frame(const MatrixX3d& V, const MatrixX3i& F, Eigen::Index f) {
  const Eigen::Vector3d p0 = V.row(F(f, 0)), e1 = V.row(F(f, 1)).transpose() - p0,
                        e2 = V.row(F(f, 2)).transpose() - p0;
  Eigen::Vector3d n = e1.cross(e2);
  n /= std::sqrt(std::max(n.norm(), 1e-300));
  Eigen::Matrix3d M;
  M << e1, e2, n;
  return M;
}

}  // namespace

Result<std::vector<MatrixX3d>> ArapInterpolants(const std::vector<MatrixX3d>& landmarks,
                                                const MatrixX3i& F, int count) {
  const Eigen::Index n = landmarks.empty() ? 0 : landmarks[0].rows();
  std::vector<MatrixX3d> out;
  const std::vector<InterpolationSample> samples =
      InterpolationSamples(static_cast<int>(landmarks.size()), count);
  // Per pair: rest frames in A, per-face rotation (quaternion) and stretch.
  int current_a = -1, current_b = -1;
  std::vector<Eigen::Quaterniond> rot;
  std::vector<Eigen::Matrix3d> stretch;
  SparseCholesky chol;
  Eigen::VectorXd area;
  for (const InterpolationSample& s : samples) {
    const MatrixX3d &A = landmarks[s.a], &B = landmarks[s.b];
    if (s.a != current_a || s.b != current_b) {
      rot.assign(F.rows(), Eigen::Quaterniond::Identity());
      stretch.assign(F.rows(), Eigen::Matrix3d::Identity());
      area.resize(F.rows());
      std::vector<Eigen::Triplet<double>> t;
      for (Eigen::Index f = 0; f < F.rows(); ++f) {
        const Eigen::Matrix3d Fa = Frame(A, F, f), Fb = Frame(B, F, f);
        area(f) = 0.5 * Fa.col(0).cross(Fa.col(1)).norm();
        const Eigen::Matrix3d M = Fb * Fa.inverse();
        Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Eigen::Matrix3d U = svd.matrixU();
        Eigen::Vector3d sigma = svd.singularValues();
        if ((U * svd.matrixV().transpose()).determinant() < 0) {
          U.col(2) *= -1;
          sigma(2) *= -1;
        }
        rot[f] = Eigen::Quaterniond(Eigen::Matrix3d(U * svd.matrixV().transpose()));
        stretch[f] = svd.matrixV() * sigma.asDiagonal() * svd.matrixV().transpose();
        // Normal equations of Σ_f area_f Σ_edges ‖x_j − x_i − target_ij‖².
        for (int k = 0; k < 3; ++k) {
          const int i = F(f, k), j = F(f, (k + 1) % 3);
          const double w = std::max(area(f), 1e-300);
          t.emplace_back(i, i, w);
          t.emplace_back(j, j, w);
          t.emplace_back(i, j, -w);
          t.emplace_back(j, i, -w);
        }
      }
      Eigen::SparseMatrix<double> L(n, n);
      L.setFromTriplets(t.begin(), t.end());
      Eigen::SparseMatrix<double> I(n, n);
      I.setIdentity();
      L += 1e-10 * L.diagonal().maxCoeff() * I;  // translation gauge, fixed below
      GLASS_RETURN_IF_ERROR(chol.Factorize(L));
      current_a = s.a;
      current_b = s.b;
    }
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Matrix3d At =
          Eigen::Quaterniond::Identity().slerp(s.t, rot[f]).toRotationMatrix() *
          ((1 - s.t) * Eigen::Matrix3d::Identity() + s.t * stretch[f]);
      const double w = std::max(area(f), 1e-300);
      for (int k = 0; k < 3; ++k) {
        const int i = F(f, k), j = F(f, (k + 1) % 3);
        const Eigen::Vector3d target = At * (A.row(j) - A.row(i)).transpose();
        rhs.row(j) += w * target.transpose();
        rhs.row(i) -= w * target.transpose();
      }
    }
    Eigen::MatrixXd X;
    GLASS_RETURN_IF_ERROR(chol.Solve(rhs, &X));
    const Eigen::RowVector3d centroid = (1 - s.t) * A.colwise().mean() + s.t * B.colwise().mean();
    MatrixX3d Y = X;
    Y.rowwise() += centroid - Y.colwise().mean();
    if (!Y.allFinite()) return Status(StatusCode::kNumericalError, "ARAP interpolation: NaN");
    out.push_back(Y);
  }
  return out;
}

const EnumNames<ShapeBaseline>& ShapeBaselineNames() {
  static const EnumNames<ShapeBaseline> names = {{"interp", ShapeBaseline::kInterp},
                                                 {"interp-energy", ShapeBaseline::kInterpEnergy},
                                                 {"arap-interp", ShapeBaseline::kArapInterp}};
  return names;
}

Result<std::vector<MatrixX3d>> BaselineShapes(ShapeBaseline method,
                                              const std::vector<MatrixX3d>& landmarks,
                                              const MatrixX3i& F, int count) {
  switch (method) {
    case ShapeBaseline::kInterp:
      return LinearInterpolants(landmarks, count);
    case ShapeBaseline::kInterpEnergy:
      return EnergyInterpolants(landmarks, F, count);
    case ShapeBaseline::kArapInterp:
      break;
  }
  return ArapInterpolants(landmarks, F, count);
}

}  // namespace glass
