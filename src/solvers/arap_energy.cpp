#include "solvers/arap_energy.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "solvers/rotation.h"

namespace glass {

ArapEnergy::ArapEnergy(const MatrixX3d& V, const MatrixX3i& F, WeightType weights)
    : V_(V), topo_(BuildTopology(static_cast<int>(V.rows()), F)) {
  W_ = EdgeWeights(V, F, topo_, weights);
  const int nslots = static_cast<int>(topo_.ring.size());
  slot_w_.resize(nslots);
  slot_wr_.resize(nslots);
  slot_v_.resize(nslots, 3);
  rest_norm_ = 0.0;
  ring_sum_ = MatrixX3d::Zero(topo_.num_vertices, 3);
  for (int i = 0; i < topo_.num_vertices; ++i)
    for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k) {
      const int j = topo_.ring[k], e = topo_.ring_edge[k];
      const bool forward = i < j;  // W_(e,0) is w_{min,max}
      slot_w_[k] = W_(e, forward ? 0 : 1);
      slot_wr_[k] = W_(e, forward ? 1 : 0);
      slot_v_.row(k) = V_.row(i) - V_.row(j);
      rest_norm_ += slot_w_[k] * slot_v_.row(k).squaredNorm();
      ring_sum_.row(i) += slot_w_[k] * slot_v_.row(k);
    }
  const double spread = V_.rows() ? (V_.rowwise() - V_.colwise().mean()).norm() : 0.0;
  gradient_scale_ = spread > 0 ? rest_norm_ / spread : 0.0;
}

namespace {

// Vertices per block of the rotation fit: S of a block is accumulated, its rotations fitted
// together (OptimalRotations: SIMD lanes), then used.
constexpr int kRotationBlock = 8;

}  // namespace

void ArapEnergy::BlockCovariances(const MatrixX3d& X, int first, int count,
                                  Eigen::Matrix3d* S) const {
  for (int q = 0; q < count; ++q) {
    const int i = first + q;
    S[q].setZero();
    for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k) {
      const Eigen::Vector3d x = (X.row(i) - X.row(topo_.ring[k])).transpose();
      S[q].noalias() += (slot_w_[k] * x) * slot_v_.row(k);
    }
  }
}

void ArapEnergy::FitRotations(const MatrixX3d& X, Rotations* R, bool warm_start) const {
  const int n = topo_.num_vertices;
  const bool warm = warm_start && static_cast<int>(R->size()) == n;
  R->resize(n);
#pragma omp parallel for schedule(static)
  for (int first = 0; first < n; first += kRotationBlock) {
    const int count = std::min(kRotationBlock, n - first);
    Eigen::Matrix3d S[kRotationBlock];
    BlockCovariances(X, first, count, S);
    OptimalRotations(count, S, warm ? &(*R)[first] : nullptr, &(*R)[first]);
  }
}

double ArapEnergy::EnergyWithRotations(const MatrixX3d& X, const Rotations& R) const {
  const int n = topo_.num_vertices;
  double e = 0.0;
#pragma omp parallel for schedule(static) reduction(+ : e)
  for (int i = 0; i < n; ++i) {
    for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k) {
      const Eigen::Vector3d x = (X.row(i) - X.row(topo_.ring[k])).transpose();
      e += slot_w_[k] * (x - R[i] * slot_v_.row(k).transpose()).squaredNorm();
    }
  }
  return e;
}

double ArapEnergy::Value(const MatrixX3d& X, Rotations* R, bool warm_start) const {
  const int n = topo_.num_vertices;
  Rotations local;
  Rotations& rot = R ? *R : local;
  const bool warm = warm_start && static_cast<int>(rot.size()) == n;
  rot.resize(n);
  double e = 0.0;
  // One pass over blocks: S_i, R_i and vertex i's energy term need only vertex i's ring. The
  // terms are summed in vertex order, as a loop over vertices would.
#pragma omp parallel for schedule(static) reduction(+ : e)
  for (int first = 0; first < n; first += kRotationBlock) {
    const int count = std::min(kRotationBlock, n - first);
    Eigen::Matrix3d S[kRotationBlock];
    BlockCovariances(X, first, count, S);
    OptimalRotations(count, S, warm ? &rot[first] : nullptr, &rot[first]);
    for (int i = first; i < first + count; ++i)
      for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k) {
        const Eigen::Vector3d x = (X.row(i) - X.row(topo_.ring[k])).transpose();
        e += slot_w_[k] * (x - rot[i] * slot_v_.row(k).transpose()).squaredNorm();
      }
  }
  return e;
}

double ArapEnergy::Gradient(const MatrixX3d& X, MatrixX3d* grad, const Rotations* fitted) const {
  Rotations own;
  const double e = fitted ? EnergyWithRotations(X, *fitted) : Value(X, &own);
  const Rotations& R = fitted ? *fitted : own;
  const int n = topo_.num_vertices;
  grad->resize(n, 3);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d lx = Eigen::Vector3d::Zero();
    for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k)
      lx += (slot_w_[k] + slot_wr_[k]) * (X.row(i) - X.row(topo_.ring[k])).transpose();
    grad->row(i) = 2.0 * (lx - GlobalStepRhs(R, i)).transpose();
  }
  return e;
}

namespace {

// Dense Hessian of the per-vertex term E_i = Σ_j w_ij ‖x_i − x_j − R_i v_ij‖² over the element
// [i, ring(i)...] (local dof 3p + c), optionally projected to PSD.
void ElementHessian(const ArapEnergy& E, const MatrixX3d& X, int i, PsdMode mode,
                    Eigen::MatrixXd* H) {
  const MeshTopology& t = E.topology();
  const int b = t.ring_offsets[i], d = t.degree(i), m = d + 1;
  const auto& w = E.slot_weight();
  const MatrixX3d& v = E.slot_rest();
  H->setZero(3 * m, 3 * m);
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  bool negative_weight = false;
  for (int p = 1; p <= d; ++p) {
    const int k = b + p - 1;
    const double wk = w[k];
    negative_weight |= wk < 0;
    const Eigen::Vector3d x = (X.row(i) - X.row(t.ring[k])).transpose();
    S.noalias() += (wk * x) * v.row(k);
    // Quadratic part 2 w (e_0 − e_p)(e_0 − e_p)ᵀ ⊗ I₃.
    for (int c = 0; c < 3; ++c) {
      (*H)(c, c) += 2 * wk;
      (*H)(3 * p + c, 3 * p + c) += 2 * wk;
      (*H)(c, 3 * p + c) -= 2 * wk;
      (*H)(3 * p + c, c) -= 2 * wk;
    }
  }
  const SignedSvd3 svd = SignedSvd(S);
  const double floor = 1e-12 * std::abs(svd.sigma(0)) + 1e-300;
  static constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
  // Columns: sqrt(c_ab) g_ab, so the rotation term is −2 G Gᵀ (c_ab ≥ 0 as σ₁ ≥ σ₂ ≥ |σ₃|).
  Eigen::MatrixXd G(3 * m, 3);
  for (int q = 0; q < 3; ++q) {
    const int a = kPairs[q][0], c = kPairs[q][1];
    const Eigen::Matrix3d T =
        svd.U.col(a) * svd.V.col(c).transpose() - svd.U.col(c) * svd.V.col(a).transpose();
    const double sc = std::sqrt(1.0 / std::max(svd.sigma(a) + svd.sigma(c), floor));
    Eigen::Vector3d g0 = Eigen::Vector3d::Zero();
    for (int p = 1; p <= d; ++p) {
      const int k = b + p - 1;
      const Eigen::Vector3d tv = w[k] * (T * v.row(k).transpose());
      g0 += tv;
      G.block<3, 1>(3 * p, q) = -sc * tv;
    }
    G.block<3, 1>(0, q) = sc * g0;
  }
  if (mode == PsdMode::kNone) {
    H->noalias() -= 2.0 * G * G.transpose();
    return;
  }
  if (negative_weight) {
    H->noalias() -= 2.0 * G * G.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(*H);
    const Eigen::VectorXd ev = mode == PsdMode::kAbs
                                   ? Eigen::VectorXd(eig.eigenvalues().cwiseAbs())
                                   : Eigen::VectorXd(eig.eigenvalues().cwiseMax(0.0));
    *H = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
    return;
  }
  // With w ≥ 0 the quadratic part is 2I in the coordinates z_j = √w_j (x_i − x_j), where the
  // rotation term is 2 P Pᵀ with PᵀP = N below. So H's eigenvalues on span(P) are 2(1 − θ_l) for
  // the eigenvalues θ_l of the 3×3 Gram matrix N, and 2 or 0 elsewhere: only the (at most three)
  // directions G f_l with θ_l > 1 need changing, a 3×3 eigenproblem instead of a 3m×3m one.
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  for (int p = 1; p <= d; ++p) {
    const int k = b + p - 1;
    if (w[k] <= 0) continue;
    const Eigen::Matrix3d Gp = G.block<3, 3>(3 * p, 0);  // = −√c w_j T v_j, so z-coords = Gp/√w_j
    N.noalias() += Gp.transpose() * Gp / w[k];
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(N);
  // Coefficient c_l of the direction G f_l: eigenvalue 2(1 − c_l θ_l). Clamp: c_l θ_l ≤ 1 (zero
  // curvature); abs: 1 − c_l θ_l = |1 − θ_l| (negative curvature reflected).
  Eigen::Vector3d coef = Eigen::Vector3d::Ones();
  for (int l = 0; l < 3; ++l) {
    const double theta = eig.eigenvalues()(l);
    if (theta > 1.0) coef(l) = mode == PsdMode::kAbs ? (2.0 - theta) / theta : 1.0 / theta;
  }
  const Eigen::MatrixXd Gf = G * eig.eigenvectors();
  H->noalias() -= 2.0 * Gf * coef.asDiagonal() * Gf.transpose();
}

}  // namespace

BlockSparseAssembler ArapEnergy::MakeHessianAssembler(const std::vector<int>& block_of_vertex,
                                                      int num_blocks) const {
  std::vector<std::vector<int>> elements(topo_.num_vertices);
  for (int i = 0; i < topo_.num_vertices; ++i) {
    elements[i].push_back(i);
    for (int k = topo_.ring_offsets[i]; k < topo_.ring_offsets[i + 1]; ++k)
      elements[i].push_back(topo_.ring[k]);
  }
  return BlockSparseAssembler(elements, block_of_vertex, num_blocks);
}

void ArapEnergy::AssembleHessian(const MatrixX3d& X, const ArapHessianOptions& options,
                                 BlockSparseAssembler* assembler) const {
  assembler->SetZero();
  const int n = topo_.num_vertices;
  // Element matrices are computed in parallel in chunks and scattered serially (scatter targets
  // overlap between neighbouring elements).
  constexpr int kChunk = 256;
  std::vector<Eigen::MatrixXd> H(kChunk);
  for (int start = 0; start < n; start += kChunk) {
    const int end = std::min(n, start + kChunk);
#pragma omp parallel for schedule(static)
    for (int i = start; i < end; ++i) ElementHessian(*this, X, i, options.psd, &H[i - start]);
    for (int i = start; i < end; ++i) assembler->Add(i, H[i - start]);
  }
}

Eigen::SparseMatrix<double> ArapEnergy::Hessian(const MatrixX3d& X,
                                                const ArapHessianOptions& options) const {
  std::vector<int> blocks(topo_.num_vertices);
  for (int i = 0; i < topo_.num_vertices; ++i) blocks[i] = i;
  BlockSparseAssembler assembler = MakeHessianAssembler(blocks, topo_.num_vertices);
  AssembleHessian(X, options, &assembler);
  return assembler.matrix();
}

double ArapEnergyValue(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X, double* relative,
                       WeightType weights) {
  const ArapEnergy energy(V, F, weights);
  const double e = energy.Value(X);
  if (relative) *relative = e / energy.rest_norm();
  return e;
}

double PaperArapEnergy(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X) {
  const double s = 1.0 / BoundingBoxDiagonal(V);
  const ArapEnergy energy(s * V, F, WeightType::kMeanValue);
  return energy.Value(s * X) / static_cast<double>(V.rows());
}

double PaperEnergyScale(const MatrixX3d& V, const MatrixX3i& F) {
  const double s = 1.0 / BoundingBoxDiagonal(V);
  return ArapEnergy(s * V, F, WeightType::kMeanValue).rest_norm() / static_cast<double>(V.rows());
}

}  // namespace glass
