#include "solvers/ceres_arap.h"

#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <chrono>
#include <thread>

#include "solvers/constraints.h"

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
  // Problems by (proximal, jacobian kind); built on first use.
  std::unique_ptr<ceres::Problem> problems[2][2];
  std::vector<char> has_rotation;  // vertex has at least one edge residual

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
    if (proximal) {
      for (int i = 0; i < n; ++i)
        p->AddResidualBlock(new ProximityCost(anchor.data() + 3 * i), nullptr, x.data() + 3 * i);
    } else {
      for (int v : fixed)
        if (p->HasParameterBlock(x.data() + 3 * v)) p->SetParameterBlockConstant(x.data() + 3 * v);
    }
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
    ceres::Problem& problem = GetProblem(proximal, options.jacobian);
    ceres::Solver::Options so;
    so.minimizer_type = ceres::TRUST_REGION;
    so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    so.linear_solver_type = LinearType(options.linear);
    so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    so.preconditioner_type = ceres::SCHUR_JACOBI;
    so.max_num_iterations = options.max_iterations;
    so.function_tolerance = options.function_tolerance;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-12;
    so.num_threads =
        options.threads > 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
    if (options.linear == CeresArapOptions::Linear::kIterativeSchur) so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    if (options.linear != CeresArapOptions::Linear::kSparseNormalCholesky) {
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

SolveReport CeresArapSolver::Solve(const MatrixX3d& targets, MatrixX3d* X,
                                   const CeresArapOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  Impl& s = *impl_;
  const int n = s.energy->num_vertices();
  rep.status = ApplyConstraints(s.fixed, targets, X, n);
  if (!rep.status.ok()) return rep;
  rep.initial_gradient_norm = s.ObjectiveGradientNorm(false, *X);
  if (options.local_global_warmup > 0) {
    LocalGlobalOptions lgo;
    lgo.anderson_depth = 5;
    lgo.max_iterations = options.local_global_warmup;
    lgo.stop = StopRule::kRelativeChange;
    lgo.tolerance = options.warmup_tolerance;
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
