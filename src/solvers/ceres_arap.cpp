#include "solvers/ceres_arap.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <ceres/rotation.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <chrono>
#include <functional>
#include <thread>

#include "common/format.h"
#include "common/limits.h"
#include "solvers/constraints.h"
#include "solvers/convergence.h"
#include "solvers/rotation.h"

namespace glass {

namespace {

// Autodiff edge residual. Parameters: x_i[3], x_j[3], q_i[4] (w, x, y, z, unit). Residuals: 3.
// `scale` points at the proximal weight √μ (1 for plain ARAP) so one problem serves every μ.
struct ArapEdgeFunctor {
  ArapEdgeFunctor(double sqrt_w, const Eigen::Vector3d& v, const double* scale)
      : sqrt_w(sqrt_w), v(v), scale(scale) {}

  template <typename T>
  bool operator()(const T* xi, const T* xj, const T* q, T* r) const {
    const T vt[3] = {T(v(0)), T(v(1)), T(v(2))};
    T rv[3];
    ceres::UnitQuaternionRotatePoint(q, vt, rv);
    const T s(sqrt_w * *scale);
    for (int k = 0; k < 3; ++k) r[k] = s * (xi[k] - xj[k] - rv[k]);
    return true;
  }

  // 3 residuals; blocks of size 3 (x_i), 3 (x_j), 4 (q_i).
  static ceres::CostFunction* Create(double sqrt_w, const Eigen::Vector3d& v, const double* scale) {
    return new ceres::AutoDiffCostFunction<ArapEdgeFunctor, 3, 3, 3, 4>(
        new ArapEdgeFunctor(sqrt_w, v, scale));
  }

  double sqrt_w;
  Eigen::Vector3d v;
  const double* scale;
};

// The same residual with hand-written Jacobians. With R(q)v = v + 2w(u×v) + 2u×(u×v), u = (x,y,z):
// ∂/∂w = 2 u×v, ∂/∂u = −2w[v]× + 2(u vᵀ + (u·v)I − 2 v uᵀ); the manifold maps them to its tangent.
class ArapEdgeCost : public ceres::SizedCostFunction<3, 3, 3, 4> {
 public:
  ArapEdgeCost(double sqrt_w, const Eigen::Vector3d& v, const double* scale)
      : sqrt_w_(sqrt_w), v_(v), scale_(scale) {}

  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const double* xi = p[0];
    const double* xj = p[1];
    const double w = p[2][0];
    const Eigen::Vector3d u(p[2][1], p[2][2], p[2][3]);
    const Eigen::Vector3d uv = u.cross(v_);
    const Eigen::Vector3d rv = v_ + 2.0 * w * uv + 2.0 * u.cross(uv);
    const double s = sqrt_w_ * *scale_;
    for (int k = 0; k < 3; ++k) r[k] = s * (xi[k] - xj[k] - rv(k));
    if (!J) return true;
    using Map33 = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
    if (J[0]) Map33(J[0], 3, 3) = s * Eigen::Matrix3d::Identity();
    if (J[1]) Map33(J[1], 3, 3) = -s * Eigen::Matrix3d::Identity();
    if (J[2]) {
      Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Jq(J[2]);
      Eigen::Matrix3d vx;
      vx << 0, -v_(2), v_(1), v_(2), 0, -v_(0), -v_(1), v_(0), 0;
      const Eigen::Matrix3d du =
          -2.0 * w * vx + 2.0 * (u * v_.transpose() + u.dot(v_) * Eigen::Matrix3d::Identity() -
                                 2.0 * v_ * u.transpose());
      Jq.col(0) = -s * 2.0 * uv;
      Jq.rightCols<3>() = -s * du;
    }
    return true;
  }

  static ceres::CostFunction* Create(double sqrt_w, const Eigen::Vector3d& v, const double* scale) {
    return new ArapEdgeCost(sqrt_w, v, scale);
  }

 private:
  double sqrt_w_;
  Eigen::Vector3d v_;
  const double* scale_;
};

// Proximity residual x_i − a_i (3 residuals, one block of 3).
class ProximityCost : public ceres::SizedCostFunction<3, 3> {
 public:
  explicit ProximityCost(const double* anchor) : a_(anchor) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    for (int k = 0; k < 3; ++k) r[k] = p[0][k] - a_[k];
    using Map33 = Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
    if (J && J[0]) Map33(J[0], 3, 3).setIdentity();
    return true;
  }

 private:
  const double* a_;  // points into the solver's anchor buffer
};

// Rotations eliminated: one block per vertex i with the residuals of its d out-edges,
//   r_p = s·√w_p ((x_i − x_jp) − R_i(X) v_p),     p = 1..d    (3d residuals; blocks x_i, x_jp),
// R_i(X) the optimal rotation of the one-ring (rotation.h), so ½Σ‖r‖² = ½E(X) and Ceres'
// gradient is the exact ∇E/2 (envelope theorem). The Jacobian includes dR_i/dX: with
// K = tr(M)I − M, M = R_iᵀS_i (= V diag(σ) Vᵀ, eigenvalues σ_a + σ_b), dR_i = R_i[ω]× and
//   ω = K⁻¹ Σ_p w_p [v_p]× R_iᵀ (dx_i − dx_jp),
// so ∂r_q/∂x_i = s√w_q (I + R_i[v_q]× Ω_i), ∂r_q/∂x_jp = s√w_q (−δ_pq I + R_i[v_q]× Ω_jp) with
// Ω_i = K⁻¹ Σ_p w_p [v_p]× R_iᵀ, Ω_jp = −K⁻¹ w_p [v_p]× R_iᵀ. Its Gauss–Newton matrix JᵀJ is
// that of the reduced energy (positive semidefinite, with the 2-ring pattern of the Hessian),
// where the joint formulation's is that of (X, R).
class ArapRingCost : public ceres::CostFunction {
 public:
  // slots: the one-ring slots of vertex i with w > 0 (CSR slots of the energy's topology).
  // drop_rotation_derivative (tests only): leave dR/dX out of the Jacobian, i.e. the
  // local-global Jacobian, which is not the residual's derivative.
  // projected_hessian: the model Jacobian S_i·A_i of ReducedModel::kProjectedHessian (below)
  // instead of the residuals' derivative.
  ArapRingCost(const ArapEnergy& energy, std::vector<int> slots, const double* scale,
               bool drop_rotation_derivative = false, bool projected_hessian = false)
      : energy_(energy),
        slots_(std::move(slots)),
        scale_(scale),
        drop_(drop_rotation_derivative),
        projected_(projected_hessian) {
    set_num_residuals(3 * static_cast<int>(slots_.size()));
    mutable_parameter_block_sizes()->assign(slots_.size() + 1, 3);
    if (projected_) RestGramRoots();
  }

  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const int d = static_cast<int>(slots_.size());
    const auto& w = energy_.slot_weight();
    const MatrixX3d& v = energy_.slot_rest();
    const Eigen::Map<const Eigen::Vector3d> xi(p[0]);
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (int q = 0; q < d; ++q) {
      const Eigen::Vector3d e = xi - Eigen::Map<const Eigen::Vector3d>(p[q + 1]);
      S.noalias() += (w[slots_[q]] * e) * v.row(slots_[q]);
    }
    if (!S.allFinite()) return false;
    const SignedSvd3 svd = SignedSvd(S);
    const Eigen::Matrix3d R = svd.U * svd.V.transpose();
    const double s = *scale_;
    for (int q = 0; q < d; ++q) {
      const int k = slots_[q];
      const Eigen::Vector3d e = xi - Eigen::Map<const Eigen::Vector3d>(p[q + 1]);
      Eigen::Map<Eigen::Vector3d>(r + 3 * q) = s * std::sqrt(w[k]) * (e - R * v.row(k).transpose());
    }
    if (!J) return true;
    // K⁻¹ = V diag(1/(σ_b + σ_c)) Vᵀ, the sums floored as in ArapEnergy::Hessian (a rank-deficient
    // or reflected ring is not twice differentiable there).
    const Eigen::Vector3d& sg = svd.sigma;
    const double floor = 1e-12 * std::max(std::abs(sg(0)), 1e-300);
    const Eigen::Vector3d inv(1.0 / std::max(sg(1) + sg(2), floor),
                              1.0 / std::max(sg(0) + sg(2), floor),
                              1.0 / std::max(sg(0) + sg(1), floor));
    Eigen::Matrix3d Kinv = svd.V * inv.asDiagonal() * svd.V.transpose();
    if (projected_) Kinv = ProjectedRotationGain(Kinv);
    auto cross = [](const Eigen::Vector3d& a) {
      Eigen::Matrix3d m;
      m << 0, -a(2), a(1), a(2), 0, -a(0), -a(1), a(0), 0;
      return m;
    };
    std::vector<Eigen::Matrix3d> A(d), B(d);  // A_p = K⁻¹ w_p [v_p]× Rᵀ, B_q = s√w_q R [v_q]×
    Eigen::Matrix3d Omega_i = Eigen::Matrix3d::Zero();
    for (int q = 0; q < d; ++q) {
      const int k = slots_[q];
      const Eigen::Matrix3d vx = cross(v.row(k).transpose());
      A[q] = Kinv * (w[k] * vx) * R.transpose();
      Omega_i += A[q];
      B[q] = drop_ ? Eigen::Matrix3d::Zero() : Eigen::Matrix3d(s * std::sqrt(w[k]) * R * vx);
    }
    using RowMajorJ = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>;
    if (J[0]) {
      RowMajorJ Ji(J[0], 3 * d, 3);
      for (int q = 0; q < d; ++q)
        Ji.middleRows<3>(3 * q) =
            s * std::sqrt(w[slots_[q]]) * Eigen::Matrix3d::Identity() + B[q] * Omega_i;
    }
    for (int b = 0; b < d; ++b) {  // neighbour j_b
      if (!J[b + 1]) continue;
      RowMajorJ Jj(J[b + 1], 3 * d, 3);
      for (int q = 0; q < d; ++q) {
        Jj.middleRows<3>(3 * q) = -(B[q] * A[b]);
        if (q == b)
          Jj.middleRows<3>(3 * q) -= s * std::sqrt(w[slots_[q]]) * Eigen::Matrix3d::Identity();
      }
    }
    return true;
  }

 private:
  // In the residual space y = (s√w_p e_p)_p the ring's reduced energy is the squared distance
  // to the orbit {(s√w_p R v_p)_p : R ∈ SO(3)}, so its Hessian/2 is I − K, K = B Kinv Bᵀ/s²
  // (B = (s√w_p R[v_p]×)_p, the orbit's tangent), rank 3, and the residual r (normal to the orbit)
  // has Kr = 0. With Q = B(BᵀB)^{-1/2} and K̂ = QᵀKQ = Gʷ^{1/2} Kinv Gʷ^{1/2} (Gʷ = BᵀB/s² =
  // Σw_p[v_p]×ᵀ[v_p]×), the model S = I − Q(I − F)Qᵀ with F = (max(I − K̂, 0))^{1/2} has
  // S² = the PSD part of I − K and Sr = r. The Jacobian S·A (A: the local-global Jacobian) is the
  // Gauss–Newton one, S = I − K (F = I − K̂), with Kinv replaced by Gʷ^{-1/2}(I − F)Gʷ^{-1/2},
  // which this returns. So JᵀJ = AᵀS²A is the ring's exact reduced Hessian/2 wherever that is
  // positive semidefinite (its eigenvalues clamped at 0 elsewhere) and Jᵀr = Aᵀr is the exact
  // gradient/2, where Gauss–Newton's AᵀS²A has (I − K)² in place of I − K.
  Eigen::Matrix3d ProjectedRotationGain(const Eigen::Matrix3d& Kinv) const {
    const Eigen::Matrix3d Khat = gram_half_ * Kinv * gram_half_;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ke;
    ke.computeDirect(Eigen::Matrix3d::Identity() - 0.5 * (Khat + Khat.transpose()));
    const Eigen::Vector3d f = ke.eigenvalues().cwiseMax(0.0).cwiseSqrt();
    const Eigen::Matrix3d ImF = ke.eigenvectors() * (Eigen::Vector3d::Ones() - f).asDiagonal() *
                                ke.eigenvectors().transpose();
    return gram_inv_half_ * ImF * gram_inv_half_;
  }

  // Gʷ^{1/2} and Gʷ^{-1/2} (eigenvalues floored at 1e-12 of the largest): they depend on the
  // rest ring alone, so they are computed once, not per evaluation.
  void RestGramRoots() {
    const auto& w = energy_.slot_weight();
    const MatrixX3d& v = energy_.slot_rest();
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
    for (int k : slots_) {
      const Eigen::Vector3d vk = v.row(k).transpose();
      G += w[k] * (vk.squaredNorm() * Eigen::Matrix3d::Identity() - vk * vk.transpose());
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> ge;
    ge.computeDirect(G);
    const double gfloor = 1e-12 * std::max(ge.eigenvalues().maxCoeff(), 1e-300);
    const Eigen::Vector3d gl = ge.eigenvalues().cwiseMax(gfloor);
    gram_half_ = ge.eigenvectors() * gl.cwiseSqrt().asDiagonal() * ge.eigenvectors().transpose();
    gram_inv_half_ = ge.eigenvectors() * gl.cwiseSqrt().cwiseInverse().asDiagonal() *
                     ge.eigenvectors().transpose();
  }

  const ArapEnergy& energy_;
  std::vector<int> slots_;
  const double* scale_;
  bool drop_;
  bool projected_;
  Eigen::Matrix3d gram_half_, gram_inv_half_;  // projected_ only (RestGramRoots)
};

// Ends LM once the exact gradient ‖∇F‖ of the objective is below the tolerance (convergence.h).
// `norm` measures it at the iterate: with the rotations eliminated, Ceres' own gradient of
// ½Σ‖r‖² is ½∇F over the free dofs; with rotation blocks (which need not be optimal mid-solve)
// it is computed from the positions, which Ceres then writes back every iteration.
class GradientStop : public ceres::IterationCallback {
 public:
  GradientStop(double threshold, std::function<double(const ceres::IterationSummary&)> norm)
      : threshold_(threshold), norm_(std::move(norm)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    return norm_(it) <= threshold_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  double threshold_;
  std::function<double(const ceres::IterationSummary&)> norm_;
};

ceres::LinearSolverType LinearType(CeresArapOptions::Linear l) {
  switch (l) {
    case CeresArapOptions::Linear::kSparseSchur:
      return ceres::SPARSE_SCHUR;
    case CeresArapOptions::Linear::kSparseNormalCholesky:
      return ceres::SPARSE_NORMAL_CHOLESKY;
    case CeresArapOptions::Linear::kIterativeSchur:
      return ceres::ITERATIVE_SCHUR;
  }
  return ceres::SPARSE_SCHUR;
}

}  // namespace

struct CeresArapSolver::Impl {
  std::unique_ptr<ArapEnergy> energy;
  std::unique_ptr<LocalGlobalSolver> warmup;  // constrained form only
  std::vector<int> fixed;
  MatrixX3d x;  // positions, row-major: vertex i at x.data()+3i
  Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor> q;  // (w, x, y, z) per vertex
  MatrixX3d anchor;
  double scale = 1.0;  // √μ on the edge residuals
  // Problems by (proximal, jacobian kind) for the joint formulation, by (proximal, model) for the
  // reduced one; built on first use.
  std::unique_ptr<ceres::Problem> problems[2][2];
  std::unique_ptr<ceres::Problem> reduced[2][2];
  std::vector<char> has_rotation;  // vertex has at least one edge residual

  // What both formulations add after their edge residuals: the proximity residuals x_i − a_i
  // (proximal form) or the fixed vertices held constant (constrained form).
  void HoldOrAnchor(bool proximal, ceres::Problem* p) {
    if (proximal) {
      for (int i = 0; i < energy->num_vertices(); ++i)
        p->AddResidualBlock(new ProximityCost(anchor.data() + 3 * i), nullptr, x.data() + 3 * i);
    } else {
      for (int v : fixed)
        if (p->HasParameterBlock(x.data() + 3 * v)) p->SetParameterBlockConstant(x.data() + 3 * v);
    }
  }

  ceres::Problem& GetProblem(bool proximal, CeresArapOptions::Jacobian jac) {
    auto& p = problems[proximal][jac == CeresArapOptions::Jacobian::kAutodiff];
    if (p) return *p;
    p = std::make_unique<ceres::Problem>();
    const MeshTopology& t = energy->topology();
    const int n = t.num_vertices;
    has_rotation.assign(n, 0);
    for (int i = 0; i < n; ++i)
      for (int k = t.ring_offsets[i]; k < t.ring_offsets[i + 1]; ++k) {
        const double w = energy->slot_weight()[k];
        if (w == 0.0) continue;  // clamped weights: no residual, no coupling
        const Eigen::Vector3d v = energy->slot_rest().row(k).transpose();
        const double sw = std::sqrt(w);
        ceres::CostFunction* cost = jac == CeresArapOptions::Jacobian::kAutodiff
                                        ? ArapEdgeFunctor::Create(sw, v, &scale)
                                        : ArapEdgeCost::Create(sw, v, &scale);
        p->AddResidualBlock(cost, nullptr, x.data() + 3 * i, x.data() + 3 * t.ring[k],
                            q.data() + 4 * i);
        has_rotation[i] = 1;
      }
    ceres::Manifold* manifold = new ceres::QuaternionManifold;
    bool used = false;
    for (int i = 0; i < n; ++i)
      if (has_rotation[i]) {
        p->SetManifold(q.data() + 4 * i, manifold);
        used = true;
      }
    if (!used) delete manifold;
    HoldOrAnchor(proximal, p.get());
    return *p;
  }

  ceres::Problem& GetReducedProblem(bool proximal, CeresArapOptions::ReducedModel model) {
    const bool projected = model == CeresArapOptions::ReducedModel::kProjectedHessian;
    auto& p = reduced[proximal][projected];
    if (p) return *p;
    p = std::make_unique<ceres::Problem>();
    const MeshTopology& t = energy->topology();
    const int n = t.num_vertices;
    for (int i = 0; i < n; ++i) {
      std::vector<int> slots;
      std::vector<double*> blocks = {x.data() + 3 * i};
      for (int k = t.ring_offsets[i]; k < t.ring_offsets[i + 1]; ++k)
        if (energy->slot_weight()[k] != 0.0) {
          slots.push_back(k);
          blocks.push_back(x.data() + 3 * t.ring[k]);
        }
      if (slots.empty()) continue;
      p->AddResidualBlock(new ArapRingCost(*energy, std::move(slots), &scale, false, projected),
                          nullptr, blocks);
    }
    HoldOrAnchor(proximal, p.get());
    return *p;
  }

  void SetRotations() {
    ArapEnergy::Rotations R;
    energy->FitRotations(x, &R);
    for (int i = 0; i < energy->num_vertices(); ++i) {
      const Eigen::Quaterniond qi(R[i]);
      q.row(i) << qi.w(), qi.x(), qi.y(), qi.z();
    }
  }

  // ‖∇F(Y)‖₂ over the free dofs, F the problem Ceres solves (without its ½): E(Y | V) with the
  // fixed vertices held, or ‖Y − anchor‖² + μE(Y | V) over all vertices (μ = scale²).
  double ObjectiveGradientNorm(bool proximal, const MatrixX3d& Y) const {
    MatrixX3d g;
    energy->Gradient(Y, &g);
    if (proximal) return (scale * scale * g + 2.0 * (Y - anchor)).norm();
    std::vector<char> held(Y.rows(), 0);
    for (int i : fixed) held[i] = 1;
    double sum = 0.0;
    for (int i = 0; i < Y.rows(); ++i)
      if (!held[i]) sum += g.row(i).squaredNorm();
    return std::sqrt(sum);
  }

  SolveReport Run(bool proximal, const CeresArapOptions& options, MatrixX3d* X,
                  std::chrono::steady_clock::time_point t0, SolveReport rep) {
    rep.gradient_scale = (proximal ? scale * scale : 1.0) * energy->gradient_scale();
    // Solve measures the start before its warm-up.
    if (proximal) rep.initial_gradient_norm = ObjectiveGradientNorm(true, *X);
    // The parameter blocks hold the start before the problem is built: Ceres checks their values
    // when a manifold is attached (uninitialised rotations aborted the process there, at random).
    x = *X;
    SetRotations();
    if (!x.allFinite() || !q.allFinite()) {
      // Ceres aborts the process on non-finite parameter blocks: refuse them here instead.
      rep.status = InvalidArgument("Ceres: initial positions or rotations are not finite");
      return rep;
    }
    const bool reduced_form = options.formulation == CeresArapOptions::Formulation::kReduced;
    ceres::Problem& problem = reduced_form ? GetReducedProblem(proximal, options.reduced_model)
                                           : GetProblem(proximal, options.jacobian);
    ceres::Solver::Options so;
    so.minimizer_type = ceres::TRUST_REGION;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    // Without rotation blocks there is nothing to eliminate: the normal equations, factorised.
    so.linear_solver_type =
        reduced_form ? ceres::SPARSE_NORMAL_CHOLESKY : LinearType(options.linear);
    so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    so.preconditioner_type = ceres::SCHUR_JACOBI;
    so.max_num_iterations = options.max_iterations;
    so.function_tolerance = options.function_tolerance;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-12;
    so.num_threads =
        options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    if (!reduced_form && options.linear == CeresArapOptions::Linear::kIterativeSchur)
      so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    // The exact gradient's stop, for the reduced formulation and for the joint one's constrained
    // form (its proximal form serves the projection's μ search, which keeps Ceres' own tests).
    const bool by_gradient = reduced_form || !proximal;
    GradientStop gradient_stop(GradientThreshold(options.gradient_tolerance,
                                                 rep.initial_gradient_norm, rep.gradient_scale),
                               [&](const ceres::IterationSummary& it) {
                                 return reduced_form ? 2.0 * it.gradient_norm
                                                     : ObjectiveGradientNorm(proximal, x);
                               });
    if (by_gradient) so.callbacks.push_back(&gradient_stop);
    if (by_gradient && !reduced_form) so.update_state_every_iteration = true;
    if (reduced_form) {
      // The exact gradient decides (Ceres' relative cost change would stop in a slow linear
      // phase, as StopRule::kRelativeChange does).
      so.function_tolerance = 0.0;
      so.parameter_tolerance = 0.0;
    }
    if (!reduced_form && options.linear != CeresArapOptions::Linear::kSparseNormalCholesky) {
      // Rotations first: they form an independent set (each residual has one), so Schur
      // elimination leaves a system on the positions alone.
      auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
      const int n = energy->num_vertices();
      for (int i = 0; i < n; ++i) {
        if (has_rotation[i]) ordering->AddElementToGroup(q.data() + 4 * i, 0);
        if (problem.HasParameterBlock(x.data() + 3 * i))
          ordering->AddElementToGroup(x.data() + 3 * i, 1);
      }
      so.linear_solver_ordering = ordering;
    }
    if (!reduced_form && options.inner_iterations) {
      auto inner = std::make_shared<ceres::ParameterBlockOrdering>();
      for (int i = 0; i < energy->num_vertices(); ++i)
        if (has_rotation[i]) inner->AddElementToGroup(q.data() + 4 * i, 0);
      so.use_inner_iterations = true;
      so.inner_iteration_ordering = inner;
      so.inner_iteration_tolerance = options.inner_iteration_tolerance;
    }
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    rep.iterations = static_cast<int>(summary.iterations.size()) - 1;
    if (summary.termination_type == ceres::FAILURE) {
      rep.status = Status(StatusCode::kNumericalError, "Ceres: " + summary.message);
    } else if (summary.termination_type == ceres::NO_CONVERGENCE) {
      rep.status = Status(StatusCode::kNoConvergence, "Ceres: " + summary.message);
    }
    if (!x.allFinite()) {
      rep.status = Status(StatusCode::kNumericalError, "Ceres: result is not finite");
    } else {
      *X = x;
    }
    rep.energy = energy->Value(*X);
    rep.relative_energy = rep.energy / energy->rest_norm();
    rep.gradient_norm = ObjectiveGradientNorm(proximal, *X);
    if (by_gradient && rep.status.ok() &&
        rep.gradient_norm > GradientThreshold(options.gradient_tolerance, rep.initial_gradient_norm,
                                              rep.gradient_scale))
      rep.status = Status(StatusCode::kNoConvergence,
                          "Ceres: relative gradient " + FormatShort(rep.relative_gradient()) +
                              " still above " + FormatShort(options.gradient_tolerance) + " (" +
                              summary.message + ")");
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  }
};

CeresArapSolver::CeresArapSolver() : impl_(std::make_unique<Impl>()) {}
CeresArapSolver::CeresArapSolver(CeresArapSolver&&) noexcept = default;
CeresArapSolver& CeresArapSolver::operator=(CeresArapSolver&&) noexcept = default;
CeresArapSolver::~CeresArapSolver() = default;

Result<CeresArapSolver> CeresArapSolver::Create(const MatrixX3d& V, const MatrixX3i& F,
                                                const std::vector<int>& fixed, WeightType weights) {
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(V, F, fixed, weights);
  if (!lg.ok()) return lg.status();
  CeresArapSolver s;
  for (double w : lg->energy().slot_weight())
    if (w < 0)
      return InvalidArgument(
          "Ceres ARAP: negative edge weight (raw cotangent on an obtuse mesh) cannot be a "
          "least-squares residual; use clamped cotangent, uniform or mean-value weights");
  s.impl_->energy = std::make_unique<ArapEnergy>(V, F, weights);
  s.impl_->warmup = std::make_unique<LocalGlobalSolver>(std::move(lg).value());
  s.impl_->fixed = fixed;
  s.impl_->x = V;
  s.impl_->q.setZero(V.rows(), 4);
  s.impl_->q.col(0).setOnes();  // identity rotations: never uninitialised memory in a block
  s.impl_->anchor = V;
  return s;
}

const ArapEnergy& CeresArapSolver::energy() const { return *impl_->energy; }

Status CeresArapOptions::Validate() const {
  if (max_iterations < 0) return InvalidArgument("Ceres: max_iterations must be >= 0");
  if (local_global_warmup < 0) return InvalidArgument("Ceres: local_global_warmup must be >= 0");
  for (const auto& [name, t] :
       {std::pair<const char*, double>{"gradient_tolerance", gradient_tolerance},
        {"function_tolerance", function_tolerance},
        {"inner_iteration_tolerance", inner_iteration_tolerance}})
    if (!(t >= 0) || !std::isfinite(t))
      return InvalidArgument(std::string("Ceres: ") + name + " must be finite and >= 0");
  return CheckThreadCount("Ceres: threads", threads);
}

SolveReport CeresArapSolver::Solve(const MatrixX3d& targets, MatrixX3d* X,
                                   const CeresArapOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  rep.status = options.Validate();
  if (!rep.status.ok()) return rep;
  Impl& s = *impl_;
  const int n = s.energy->num_vertices();
  rep.status = ApplyConstraints(s.fixed, targets, X, n);
  if (!rep.status.ok()) return rep;
  rep.initial_gradient_norm = s.ObjectiveGradientNorm(false, *X);
  if (options.local_global_warmup > 0) {
    LocalGlobalOptions lgo;
    lgo.anderson_depth = 5;
    lgo.max_iterations = options.local_global_warmup;
    lgo.stop = StopRule::kGradient;
    lgo.tolerance = options.gradient_tolerance;
    const SolveReport w = s.warmup->Solve(targets, X, lgo);
    rep.inner_iterations = w.iterations;
    if (!w.status.ok() && w.status.code() != StatusCode::kNoConvergence) {
      rep.status = w.status;
      return rep;
    }
  }
  s.scale = 1.0;
  return s.Run(false, options, X, t0, rep);
}

SolveReport CeresArapSolver::SolveProximal(const MatrixX3d& anchor, double mu, MatrixX3d* X,
                                           const CeresArapOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  rep.status = options.Validate();
  if (!rep.status.ok()) return rep;
  Impl& s = *impl_;
  const int n = s.energy->num_vertices();
  if (X->rows() != n || anchor.rows() != n) {
    rep.status = InvalidArgument("proximal ARAP: pose sizes differ from the mesh");
    return rep;
  }
  if (!(mu >= 0) || !std::isfinite(mu)) {
    rep.status = InvalidArgument("proximal ARAP: weight μ must be finite and ≥ 0");
    return rep;
  }
  s.anchor = anchor;
  s.scale = std::sqrt(mu);
  return s.Run(true, options, X, t0, rep);
}

namespace {

// For the test probes below: vertex `vertex`'s ring block (its slots with w > 0) and its parameter
// pointers into `pose`, a copy of X that the probes perturb in place.
struct RingProbe {
  static constexpr double kUnitScale = 1.0;  // the residuals' scale s
  MatrixX3d pose;                            // row-major: vertex i at pose.data() + 3i
  std::vector<int> slots;
  std::vector<const double*> params;
  RingProbe(const ArapEnergy& energy, const MatrixX3d& X, int vertex) : pose(X) {
    const MeshTopology& t = energy.topology();
    params.push_back(pose.data() + 3 * vertex);
    for (int k = t.ring_offsets[vertex]; k < t.ring_offsets[vertex + 1]; ++k)
      if (energy.slot_weight()[k] != 0.0) {
        slots.push_back(k);
        params.push_back(pose.data() + 3 * t.ring[k]);
      }
  }
  RingProbe(const RingProbe&) = delete;  // params point into pose
  RingProbe& operator=(const RingProbe&) = delete;
};

}  // namespace

RingResidualCheck EvaluateRingResidual(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X,
                                       int vertex, bool drop_rotation_derivative) {
  RingResidualCheck out;
  const ArapEnergy energy(V, F);
  RingProbe probe(energy, X, vertex);  // not const: the probes perturb its pose
  if (probe.slots.empty()) return out;
  const std::vector<const double*>& params = probe.params;
  ArapRingCost cost(energy, probe.slots, &RingProbe::kUnitScale, drop_rotation_derivative);
  std::vector<double> r(cost.num_residuals());
  if (!cost.Evaluate(params.data(), r.data(), nullptr)) return out;
  for (double x : r) out.squared_norm += x * x;
  // Central differences, step h = 1e-6 (error O(h²) + O(ε/h), ~1e-10 at unit scale), block by
  // block and coordinate by coordinate, against the analytic Jacobians.
  const int nr = cost.num_residuals();
  std::vector<std::vector<double>> jac(params.size(), std::vector<double>(3 * nr));
  std::vector<double*> jp(params.size());
  for (size_t b = 0; b < params.size(); ++b) jp[b] = jac[b].data();
  if (!cost.Evaluate(params.data(), r.data(), jp.data())) return out;
  std::vector<double> rp(nr), rm(nr);
  double worst = 0, scale = 0;
  const double h = 1e-6;
  for (size_t b = 0; b < params.size(); ++b)
    for (int c = 0; c < 3; ++c) {
      double* x = const_cast<double*>(params[b]) + c;
      const double keep = *x;
      *x = keep + h;
      const bool okp = cost.Evaluate(params.data(), rp.data(), nullptr);
      *x = keep - h;
      const bool okm = cost.Evaluate(params.data(), rm.data(), nullptr);
      *x = keep;
      if (!okp || !okm) return out;
      for (int k = 0; k < nr; ++k) {
        const double analytic = jac[b][3 * k + c];  // row-major nr×3
        worst = std::max(worst, std::abs(analytic - (rp[k] - rm[k]) / (2 * h)));
        scale = std::max(scale, std::abs(analytic));
      }
    }
  out.gradient_checker_error = worst / std::max(scale, 1e-300);
  out.gradient_checker_ok = out.gradient_checker_error < 1e-6;
  return out;
}

RingModelCheck EvaluateRingModel(const MatrixX3d& V, const MatrixX3i& F, const MatrixX3d& X,
                                 int vertex, CeresArapOptions::ReducedModel model) {
  RingModelCheck out;
  const ArapEnergy energy(V, F);
  RingProbe probe(energy, X, vertex);  // not const: the probes perturb its pose
  if (probe.slots.empty()) return out;
  const std::vector<const double*>& params = probe.params;
  const ArapRingCost exact(energy, probe.slots, &RingProbe::kUnitScale);
  const ArapRingCost tested(energy, probe.slots, &RingProbe::kUnitScale, false,
                            model == CeresArapOptions::ReducedModel::kProjectedHessian);
  const int nr = exact.num_residuals(), nb = static_cast<int>(params.size()), n = 3 * nb;
  // r and the dense Jacobian (nr × n) of a cost at the current parameters.
  auto evaluate = [&](const ArapRingCost& cost, Eigen::VectorXd* r, Eigen::MatrixXd* J) {
    r->resize(nr);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> blocks(
        nb, Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>(nr, 3));
    std::vector<double*> jp(nb);
    for (int b = 0; b < nb; ++b) jp[b] = blocks[b].data();
    if (!cost.Evaluate(params.data(), r->data(), J ? jp.data() : nullptr)) return false;
    if (J) {
      J->resize(nr, n);
      for (int b = 0; b < nb; ++b) J->middleCols<3>(3 * b) = blocks[b];
    }
    return true;
  };
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  if (!evaluate(tested, &r, &J)) return out;
  const Eigen::VectorXd model_gradient = J.transpose() * r;
  const Eigen::MatrixXd model_hessian = J.transpose() * J;
  Eigen::VectorXd g(n), rp, rm;
  Eigen::MatrixXd H(n, n), Jp, Jm;
  const double h = 1e-5;
  for (int c = 0; c < n; ++c) {
    double* x = const_cast<double*>(params[c / 3]) + c % 3;
    const double keep = *x;
    *x = keep + h;
    const bool okp = evaluate(exact, &rp, &Jp);
    *x = keep - h;
    const bool okm = evaluate(exact, &rm, &Jm);
    *x = keep;
    if (!okp || !okm) return out;
    g(c) = 0.25 * (rp.squaredNorm() - rm.squaredNorm()) / h;
    H.col(c) = (Jp.transpose() * rp - Jm.transpose() * rm) / (2 * h);
  }
  H = 0.5 * (H + H.transpose()).eval();
  out.gradient_error = (model_gradient - g).norm() / std::max(g.norm(), 1e-300);
  out.hessian_error = (model_hessian - H).norm() / std::max(H.norm(), 1e-300);
  const Eigen::VectorXd eh = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(H).eigenvalues();
  const Eigen::VectorXd em =
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(model_hessian).eigenvalues();
  const double top = std::max(eh.cwiseAbs().maxCoeff(), 1e-300);
  out.min_hessian_eigenvalue = eh.minCoeff() / top;
  out.min_model_eigenvalue = em.minCoeff() / top;
  return out;
}

EdgeResidualCheck EvaluateEdgeResidual(bool autodiff, double weight, const double v[3],
                                       const double xi[3], const double xj[3], const double q[4]) {
  static const double one = 1.0;
  const Eigen::Vector3d vv(v[0], v[1], v[2]);
  std::unique_ptr<ceres::CostFunction> cost(
      autodiff ? ArapEdgeFunctor::Create(std::sqrt(weight), vv, &one)
               : ArapEdgeCost::Create(std::sqrt(weight), vv, &one));
  EdgeResidualCheck out{};
  const double* params[3] = {xi, xj, q};
  double* jac[3] = {out.jacobian_xi, out.jacobian_xj, out.jacobian_q};
  cost->Evaluate(params, out.residual, jac);
  ceres::QuaternionManifold manifold;
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, nullptr, &manifold};
  ceres::NumericDiffOptions nd;
  ceres::GradientChecker checker(cost.get(), &manifolds, nd);
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(params, 1e-7, &results);
  // Ceres' relative error blows up on entries that are zero up to round-off (1e-16 vs 5e-16 is
  // "relative error 1.5"), so judge by the absolute difference against the Jacobian's scale.
  double worst = 0, scale = 0;
  for (size_t b = 0; b < results.local_jacobians.size(); ++b) {
    worst = std::max(
        worst,
        (results.local_jacobians[b] - results.local_numeric_jacobians[b]).cwiseAbs().maxCoeff());
    scale = std::max(scale, results.local_jacobians[b].cwiseAbs().maxCoeff());
  }
  out.gradient_checker_error = worst / std::max(scale, 1e-300);
  out.gradient_checker_ok = results.return_value && out.gradient_checker_error < 1e-7;
  return out;
}

}  // namespace glass
