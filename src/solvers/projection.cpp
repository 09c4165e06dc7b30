#include "solvers/projection.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/format.h"
#include "solvers/arap_energy.h"
#include "solvers/ceres_arap.h"
#include "solvers/local_global.h"
#include "solvers/newton.h"
#include "solvers/sparse_cholesky.h"

namespace glass {

const EnumNames<ProjectionSolver>& ProjectionSolverNames() {
  static const EnumNames<ProjectionSolver> names = {
      {"local-global", ProjectionSolver::kLocalGlobal},
      {"newton", ProjectionSolver::kNewton},
      {"ceres", ProjectionSolver::kCeres}};
  return names;
}

Result<ProjectionSolver> ProjectionSolverFromName(const std::string& name) {
  ProjectionSolver s;
  std::string valid;
  if (FindEnum(name, ProjectionSolverNames(), &s, &valid)) return s;
  return InvalidArgument("unknown solver '" + name + "' (expected " + valid + ")");
}

const char* ProjectionSolverName(ProjectionSolver s) {
  return EnumName(s, ProjectionSolverNames());
}

const char* ProjectionOutcomeName(ProjectionOutcome o) {
  switch (o) {
    case ProjectionOutcome::kProjected:
      return "projected";
    case ProjectionOutcome::kAlreadyFeasible:
      return "already feasible";
    case ProjectionOutcome::kRejected:
      return "rejected";
    case ProjectionOutcome::kFailed:
      return "failed";
  }
  return "?";
}

struct ArapProjector::Impl {
  ProjectionOptions options;
  std::unique_ptr<ArapEnergy> energy;
  Eigen::SparseMatrix<double> A;  // 2L: the global-step matrix of ARAP (all vertices)
  // The largest weight the search tries. Past it I + μA no longer resolves the proximity term
  // in double precision (μ·max A_ii ≤ 1e10 keeps its unit eigenvalues to ~1e-6), and the inner
  // minimiser is already the ARAP local minimum the candidate descends to: if that is above τ
  // (a mirror image or an eversion of the seed), no weight reaches τ.
  double mu_max = 0.0;
  SparseCholesky lg_cholesky{CholeskyMethod::kSimplicial};
  std::unique_ptr<NewtonSolver> newton;
  std::unique_ptr<CeresArapSolver> ceres;
  MatrixX3i F;

  double Objective(const MatrixX3d& X, const MatrixX3d& C, double mu, ArapEnergy::Rotations* R,
                   bool warm, double* e) const {
    *e = energy->Value(X, R, warm);
    return (X - C).squaredNorm() + mu * *e;
  }

  // The Newton solver on the seed (kNewton, and kLocalGlobal's fallback), built once.
  Status EnsureNewton() {
    if (newton) return Status::Ok();
    Result<NewtonSolver> made = NewtonSolver::Create(energy->rest(), F, {}, options.weights);
    if (!made.ok()) return made.status();
    newton = std::make_unique<NewtonSolver>(std::move(made).value());
    return Status::Ok();
  }

  // Local-global on F(X) = ‖X − C‖² + μE: global step (I + μA) X = C + μ b(R).
  Status LocalGlobal(const MatrixX3d& C, double mu, MatrixX3d* X, int* iterations) {
    const int n = energy->num_vertices();
    Eigen::SparseMatrix<double> M = mu * A;
    for (int k = 0; k < n; ++k) M.coeffRef(k, k) += 1.0;
    GLASS_RETURN_IF_ERROR(lg_cholesky.Factorize(M));
    ArapEnergy::Rotations R;
    double e = 0;
    Eigen::MatrixXd u = *X;
    double f = Objective(*X, C, mu, &R, false, &e);
    if (f == 0)
      return Status::Ok();  // X = C, a rest copy: the minimum (no relative change to test)
    auto objective = [&](const Eigen::MatrixXd& next, bool) {
      *X = next;
      return Objective(*X, C, mu, &R, true, &e);
    };
    auto global = [&](Eigen::MatrixXd* g) {
      Eigen::MatrixXd b(n, 3);
#pragma omp parallel for schedule(static)
      for (int i = 0; i < n; ++i) {
        b.row(i) = C.row(i) + mu * energy->GlobalStepRhs(R, i).transpose();
      }
      return lg_cholesky.Solve(b, g);
    };
    LocalGlobalOptions o;
    o.anderson_depth = 5;
    // The QR: every augmentation result was measured with its iterates (they reproduce bit for
    // bit); the normal equations are faster but round differently.
    o.anderson_least_squares = AndersonLeastSquares::kPivotedQr;
    // The projection's outer loop decides (E ≤ τ); each inner solve only needs to be done.
    o.stop = StopRule::kRelativeChange;
    o.tolerance = 1e-12;
    o.max_iterations = options.inner_max_iterations;
    SolveReport rep;
    const bool converged = RunLocalGlobalLoop(objective, global, {}, 0.0, o, &u, &f, &rep);
    *X = u;
    *iterations += rep.iterations;
    if (!rep.status.ok()) return rep.status;
    if (converged) return Status::Ok();
    if (!options.newton_fallback)
      return Status(StatusCode::kNoConvergence, "projection: local-global did not converge");
    GLASS_RETURN_IF_ERROR(EnsureNewton());  // built on first need: most never fall back
    const Status fallback = Newton(C, mu, X, iterations);
    if (!fallback.ok())
      return Status(fallback.code(),
                    "projection: local-global did not converge in " +
                        std::to_string(o.max_iterations) +
                        " iterations, nor Newton from its last iterate: " + fallback.message());
    return Status::Ok();
  }

  // Newton on F = μ(E + ‖X − C‖²/μ): the one NewtonSolver, proximal with λ = 1/μ (exact Hessian
  // where ∇²E + 2λI is PD, else |λ|-modified per vertex; Armijo search).
  Status Newton(const MatrixX3d& C, double mu, MatrixX3d* X, int* iterations) {
    NewtonOptions o;
    o.stop = StopRule::kRelativeChange;
    o.tolerance = 1e-14;
    o.max_iterations = 200;
    o.psd = PsdMode::kAbs;
    const SolveReport r = newton->SolveProximal(MatrixX3d(0, 3), C, 1.0 / mu, X, o);
    *iterations += r.iterations;
    return r.status;
  }

  Status Ceres(const MatrixX3d& C, double mu, MatrixX3d* X, int* iterations) {
    CeresArapOptions o;
    o.jacobian = options.ceres_autodiff ? CeresArapOptions::Jacobian::kAutodiff
                                        : CeresArapOptions::Jacobian::kAnalytic;
    o.function_tolerance = 1e-14;
    o.max_iterations = 200;
    const SolveReport r = ceres->SolveProximal(C, mu, X, o);
    *iterations += r.iterations;
    return r.status;
  }
};

ArapProjector::ArapProjector() : impl_(std::make_unique<Impl>()) {}
ArapProjector::ArapProjector(ArapProjector&&) noexcept = default;
ArapProjector& ArapProjector::operator=(ArapProjector&&) noexcept = default;
ArapProjector::~ArapProjector() = default;

Result<ArapProjector> ArapProjector::Create(const MatrixX3d& W, const MatrixX3i& F,
                                            const ProjectionOptions& options) {
  if (!W.allFinite()) return InvalidArgument("projection: seed has non-finite coordinates");
  if (F.size() && (F.minCoeff() < 0 || F.maxCoeff() >= W.rows()))
    return InvalidArgument("projection: face index out of range for the seed's vertices");
  if (!(options.tolerance > 0) || !(options.reject_threshold >= options.tolerance))
    return InvalidArgument("projection: need 0 < tolerance <= reject threshold");
  if (options.inner_max_iterations < 1)
    return InvalidArgument("projection: inner_max_iterations must be at least 1");
  ArapProjector p;
  Impl& s = *p.impl_;
  s.options = options;
  s.F = F;
  s.energy = std::make_unique<ArapEnergy>(W, F, options.weights);
  if (!(s.energy->rest_norm() > 0)) return InvalidArgument("projection: seed mesh has no edges");
  s.A = 2.0 * WeightedLaplacian(s.energy->topology(), s.energy->weights());
  s.mu_max = 1e10 / std::max(s.A.diagonal().maxCoeff(), 1e-300);
  if (options.solver == ProjectionSolver::kNewton) GLASS_RETURN_IF_ERROR(s.EnsureNewton());
  if (options.solver == ProjectionSolver::kCeres) {
    Result<CeresArapSolver> c = CeresArapSolver::Create(W, F, {}, options.weights);
    if (!c.ok()) return c.status();
    s.ceres = std::make_unique<CeresArapSolver>(std::move(c).value());
  }
  return p;
}

Result<double> ArapProjector::SolveForWeight(const MatrixX3d& candidate, double mu, MatrixX3d* X,
                                             int* iterations) {
  Impl& s = *impl_;
  int local = 0;
  int* it = iterations ? iterations : &local;
  Status st;
  switch (s.options.solver) {
    case ProjectionSolver::kNewton:
      st = s.Newton(candidate, mu, X, it);
      if (st.code() == StatusCode::kNoConvergence)
        st = Status(StatusCode::kNoConvergence, "projection: " + st.message());
      break;
    case ProjectionSolver::kLocalGlobal:
      st = s.LocalGlobal(candidate, mu, X, it);
      break;
    case ProjectionSolver::kCeres:
      st = s.Ceres(candidate, mu, X, it);
      break;
  }
  if (!st.ok()) return st;
  return s.energy->RelativeValue(*X);
}

ProjectionReport ArapProjector::Project(const MatrixX3d& candidate, MatrixX3d* X) {
  const auto t0 = std::chrono::steady_clock::now();
  Impl& s = *impl_;
  const ProjectionOptions& o = s.options;
  ProjectionReport rep;
  auto finish = [&]() {
    rep.distance_to_candidate = (*X - candidate).norm();
    rep.distance_seed = (s.energy->rest() - candidate).norm();
    rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return rep;
  };
  *X = candidate;
  if (candidate.rows() != s.energy->num_vertices() || !candidate.allFinite()) {
    rep.status = InvalidArgument("projection: candidate has " + std::to_string(candidate.rows()) +
                                 " vertices (seed has " + std::to_string(s.energy->num_vertices()) +
                                 ") or non-finite values");
    return finish();
  }
  rep.energy_before = s.energy->RelativeValue(candidate);
  rep.energy_after = rep.energy_before;
  if (rep.energy_before <= o.tolerance) {
    rep.outcome = ProjectionOutcome::kAlreadyFeasible;
    return finish();
  }
  if (rep.energy_before > o.reject_threshold) {
    rep.outcome = ProjectionOutcome::kRejected;
    return finish();
  }
  // Search on log μ: E_rel(μ) falls from energy_before (μ = 0) towards 0. Bracket by factors of 10
  // from μ₀ = #V / Σw‖v_ij‖² (balances the two terms for unit displacements), then safeguarded
  // secant steps on (log μ, log E_rel), warm-starting every solve from the previous X.
  // Aim inside the band [τ(1 − acc), τ] so the result is feasible (E_rel ≤ τ) and within acc.
  const double target = std::log(o.tolerance * (1.0 - 0.5 * o.relative_accuracy));
  double lo = -INFINITY, hi = INFINITY;  // log μ with E_rel above / below τ
  double f_lo = std::log(rep.energy_before), f_hi = -INFINITY;
  // (μ₀ scales as 1/length², so on a tiny mesh it may start at the cap.)
  const double log_mu_max = std::log(s.mu_max);  // compared in logs: exp(log x) may exceed x
  double log_mu = std::min(std::log(s.energy->num_vertices() / s.energy->rest_norm()), log_mu_max);
  MatrixX3d best = candidate;
  double best_err = INFINITY;
  MatrixX3d Xk = candidate;
  for (int step = 0; step < o.max_search_steps; ++step) {
    ++rep.search_steps;
    const double mu = std::exp(log_mu);
    Result<double> e = SolveForWeight(candidate, mu, &Xk, &rep.solver_iterations);
    if (!e.ok()) {
      rep.status =
          Status(e.status().code(), e.status().message() + " (μ = " + FormatShort(mu) +
                                        ", search step " + std::to_string(rep.search_steps) + ")");
      *X = candidate;
      return finish();
    }
    const double err = 1.0 - *e / o.tolerance;  // ≥ 0 when feasible
    if (err >= 0 && err < best_err) {
      best = Xk;  // keep the best feasible iterate
      best_err = err;
      rep.mu = mu;
      rep.energy_after = *e;
    }
    if (err >= 0 && err < o.relative_accuracy) break;
    const double fe = std::log(std::max(*e, 1e-300));
    if (fe > target) {
      lo = log_mu;
      f_lo = fe;
    } else {
      hi = log_mu;
      f_hi = fe;
    }
    if (!std::isfinite(hi)) {
      if (log_mu >= log_mu_max) {
        // Another basin keeps an energy of the candidate's order; a fall by more than 10⁶ that
        // still ends above τ is the floor of the conditioned solve (μ_max), not a basin.
        const bool floor = *e < 1e-6 * rep.energy_before;
        rep.status = Status(
            StatusCode::kNoConvergence,
            "projection: E_rel stays at " + FormatShort(*e) + " > τ = " + FormatShort(o.tolerance) +
                " however strongly the energy is weighted (μ up to " + FormatShort(mu) + "): " +
                (floor
                     ? "τ lies below what round-off lets this mesh reach (the candidate's E_rel " +
                           FormatShort(rep.energy_before) + " fell by " +
                           FormatShort(rep.energy_before / *e) +
                           " at the largest weight the solve allows); use a larger τ"
                     : "the candidate (E_rel " + FormatShort(rep.energy_before) +
                           ") lies in another basin of the ARAP energy than the seed, e.g. a "
                           "mirror image or an inverted region"));
        *X = candidate;
        return finish();
      }
      log_mu = std::min(log_mu + std::log(10.0), log_mu_max);
    } else if (!std::isfinite(lo)) {
      log_mu -= std::log(10.0);
    } else {
      // Secant between the bracket ends, kept inside the middle 90% of the bracket.
      double next = lo + (target - f_lo) * (hi - lo) / (f_hi - f_lo);
      if (!std::isfinite(next)) next = 0.5 * (lo + hi);
      next = std::clamp(next, lo + 0.05 * (hi - lo), hi - 0.05 * (hi - lo));
      log_mu = next;
    }
  }
  if (best_err == INFINITY) {
    rep.status = Status(StatusCode::kNoConvergence,
                        "projection: no weight μ brought the energy below the tolerance");
    return finish();
  }
  *X = best;
  rep.outcome = ProjectionOutcome::kProjected;
  if (best_err >= o.relative_accuracy)
    rep.status =
        Status(StatusCode::kNoConvergence, "projection: E_rel within " + std::to_string(best_err) +
                                               " of τ, not " + std::to_string(o.relative_accuracy));
  return finish();
}

ProjectionReport ProjectShape(const MatrixX3d& W, const MatrixX3i& F, const MatrixX3d& candidate,
                              MatrixX3d* X, const ProjectionOptions& options) {
  Result<ArapProjector> p = ArapProjector::Create(W, F, options);
  if (!p.ok()) {
    ProjectionReport rep;
    rep.status = p.status();
    *X = candidate;
    return rep;
  }
  return p->Project(candidate, X);
}

}  // namespace glass
