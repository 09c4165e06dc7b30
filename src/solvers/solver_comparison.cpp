#include "solvers/solver_comparison.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/format.h"
#include "solvers/ceres_arap.h"
#include "solvers/newton.h"

namespace glass {

namespace {

// The columns every row shares once all solvers have run: the gap of `measure(row)` to the
// smallest over the rows with a result that did not fail, and (with hessian_check) the Hessian
// check of E at the row's result on the vertices `free`. Rows without a result get neither.
template <class Measure>
void FinishRows(const ArapEnergy& E, const std::vector<int>& free, bool hessian_check,
                const Measure& measure, std::vector<SolverRow>* rows) {
  double best = std::numeric_limits<double>::infinity();
  for (const SolverRow& r : *rows)
    if (r.has_result &&
        (r.report.status.ok() || r.report.status.code() == StatusCode::kNoConvergence))
      best = std::min(best, measure(r));
  for (SolverRow& r : *rows) {
    if (!r.has_result) {
      r.gap = std::numeric_limits<double>::quiet_NaN();
      r.hessian_message = "no result";
      continue;
    }
    r.gap = best > 0 && std::isfinite(best) ? (measure(r) - best) / best : 0.0;
    if (!hessian_check) continue;
    Result<HessianCheck> h = CheckHessian(E, r.X, free);
    r.hessian_ok = h.ok();
    if (h.ok())
      r.hessian = *h;
    else
      r.hessian_message = h.status().message();
  }
}

}  // namespace

Result<std::vector<SolverRow>> CompareSolvers(const MatrixX3d& V, const MatrixX3i& F,
                                              const std::vector<int>& fixed,
                                              const MatrixX3d& targets, const MatrixX3d& initial,
                                              const SolverComparisonOptions& options) {
  if (initial.rows() != V.rows())
    return InvalidArgument("solvers: the initial pose has " + std::to_string(initial.rows()) +
                           " vertices, the mesh " + std::to_string(V.rows()));
  if (fixed.empty())
    return InvalidArgument("solvers: no fixed vertex (the minimum is then any rigid motion)");
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(V, F, fixed);
  if (!lg.ok()) return lg.status();
  Result<NewtonSolver> nt = NewtonSolver::Create(V, F, fixed);
  if (!nt.ok()) return nt.status();
  const int omp_threads = omp_get_max_threads();
  std::vector<SolverRow> rows;
  const bool all = options.ceres == SolverComparisonOptions::Ceres::kAll;
  const int total = 3 + (options.ceres == SolverComparisonOptions::Ceres::kNone ? 0 : all ? 8 : 1);
  auto add = [&](const std::string& name, int threads, auto&& solve) {
    SolverRow row;
    row.name = name;
    row.threads = threads;
    row.X = initial;
    row.report = solve(&row.X);
    rows.push_back(std::move(row));
    if (options.on_row) options.on_row(rows.back(), static_cast<int>(rows.size()), total);
  };
  for (int depth : {0, 8}) {  // 8: the fastest depth with the normal equations (bench_solvers)
    LocalGlobalOptions o;
    o.tolerance = options.tolerance;
    o.max_iterations = options.max_iterations;
    o.anderson_depth = depth;
    add(depth ? "anderson" : "local-global", omp_threads,
        [&](MatrixX3d* X) { return lg->Solve(targets, X, o); });
  }
  {
    NewtonOptions o;
    o.tolerance = options.tolerance;
    o.max_iterations = 200;
    add("newton", omp_threads, [&](MatrixX3d* X) { return nt->Solve(targets, X, o); });
  }
  if (options.ceres != SolverComparisonOptions::Ceres::kNone) {
    Result<CeresArapSolver> cs = CeresArapSolver::Create(V, F, fixed);
    if (!cs.ok()) return cs.status();
    using J = CeresArapOptions::Jacobian;
    using L = CeresArapOptions::Linear;
    for (auto [jac, jname] : {std::pair{J::kAnalytic, "analytic"}, {J::kAutodiff, "autodiff"}})
      for (auto [lin, lname] : {std::pair{L::kIterativeSchur, "iterative-schur"},
                                {L::kSparseSchur, "sparse-schur"},
                                {L::kSparseNormalCholesky, "sparse-normal"}}) {
        CeresArapOptions o;  // Ceres' own stop (function tolerance 1e-8, 50 LM iterations)
        if (!all && (jac != o.jacobian || lin != o.linear)) continue;
        o.jacobian = jac;
        o.linear = lin;
        o.threads = options.ceres_threads;
        const int threads = lin == L::kIterativeSchur ? 1 : std::max(1, options.ceres_threads);
        add(std::string("ceres-") + jname + "-" + lname, threads,
            [&](MatrixX3d* X) { return cs->Solve(targets, X, o); });
      }
    if (all) {
      // Rotations eliminated, LM from the start itself (no warm-up), the exact-gradient stop:
      // on the rings' projected exact Hessians (the default model), then on Gauss–Newton's.
      using M = CeresArapOptions::ReducedModel;
      for (auto [model, name] : {std::pair{M::kProjectedHessian, "ceres-reduced-plain-start"},
                                 {M::kGaussNewton, "ceres-reduced-gn-plain-start"}}) {
        CeresArapOptions o;
        o.formulation = CeresArapOptions::Formulation::kReduced;
        o.reduced_model = model;
        o.local_global_warmup = 0;
        o.max_iterations = 1000;
        o.gradient_tolerance = options.tolerance;
        o.threads = options.ceres_threads;
        add(name, std::max(1, options.ceres_threads),
            [&](MatrixX3d* X) { return cs->Solve(targets, X, o); });
      }
    }
  }
  FinishRows(
      lg->energy(), lg->constraints().free, options.hessian_check,
      [](const SolverRow& r) { return r.report.energy; }, &rows);
  return rows;
}

Result<std::vector<SolverRow>> CompareProjectionSolvers(
    const MatrixX3d& W, const MatrixX3i& F, const MatrixX3d& candidate,
    const ProjectionOptions& options, bool hessian_check,
    const std::function<void(const SolverRow&, int, int)>& on_row) {
  if (candidate.rows() != W.rows())
    return InvalidArgument("solvers: the candidate has " + std::to_string(candidate.rows()) +
                           " vertices, the seed " + std::to_string(W.rows()));
  const ArapEnergy E(W, F, options.weights);
  const double before = E.RelativeValue(candidate);
  if (!(before > options.tolerance))
    return InvalidArgument("solvers: the candidate is already feasible (relative energy " +
                           FormatShort(before) + " ≤ tolerance): nothing to project");
  if (before > options.reject_threshold)
    return InvalidArgument("solvers: the candidate's relative energy " + FormatShort(before) +
                           " is above the reject threshold (raise --reject)");
  const int omp_threads = omp_get_max_threads();
  MatrixX3d g;
  E.Gradient(candidate, &g);
  const double candidate_gradient = g.norm();  // ‖∇E(W*)‖: the proximal start's is μ times it
  std::vector<SolverRow> rows;
  struct Choice {
    const char* name;
    ProjectionSolver solver;
    bool autodiff;
  };
  const std::vector<Choice> choices = {{"local-global", ProjectionSolver::kLocalGlobal, false},
                                       {"newton", ProjectionSolver::kNewton, false},
                                       {"ceres-analytic", ProjectionSolver::kCeres, false},
                                       {"ceres-autodiff", ProjectionSolver::kCeres, true}};
  for (const Choice& c : choices) {
    ProjectionOptions o = options;
    o.solver = c.solver;
    o.ceres_autodiff = c.autodiff;
    o.newton_fallback = false;  // each row is its own solver's answer
    Result<ArapProjector> projector = ArapProjector::Create(W, F, o);
    if (!projector.ok()) return projector.status();
    SolverRow row;
    row.name = c.name;
    row.threads = c.solver == ProjectionSolver::kCeres ? 1 : omp_threads;
    const ProjectionReport pr = projector->Project(candidate, &row.X);
    row.report.status = pr.status;
    if (pr.outcome == ProjectionOutcome::kFailed && pr.status.ok())
      row.report.status = Status(StatusCode::kNumericalError, "projection failed");
    // Only kProjected leaves a feasible shape in X (the candidate was neither feasible nor
    // rejected, checked above); otherwise X is W* itself.
    row.has_result = pr.outcome == ProjectionOutcome::kProjected;
    row.report.energy = E.Value(row.X);
    row.report.relative_energy = row.report.energy / E.rest_norm();
    row.report.iterations = pr.search_steps;
    row.report.inner_iterations = pr.solver_iterations;
    row.report.seconds = pr.seconds;
    row.distance = (row.X - candidate).norm();
    row.mu = pr.mu;
    E.Gradient(row.X, &g);
    row.report.gradient_norm = (2.0 * (row.X - candidate) + pr.mu * g).norm();
    row.report.initial_gradient_norm = pr.mu * candidate_gradient;
    row.report.gradient_scale = pr.mu * E.gradient_scale();
    if (!row.has_result)  // energy stays W*'s; nothing else describes a projection
      row.distance = row.mu = row.report.gradient_norm = std::numeric_limits<double>::quiet_NaN();
    rows.push_back(std::move(row));
    if (on_row)
      on_row(rows.back(), static_cast<int>(rows.size()), static_cast<int>(choices.size()));
  }
  std::vector<int> all(W.rows());
  for (int i = 0; i < static_cast<int>(W.rows()); ++i) all[i] = i;
  FinishRows(
      E, all, hessian_check, [](const SolverRow& r) { return r.distance; }, &rows);
  // The proximal objective's Hessian is 2I + μ∇²E.
  for (SolverRow& r : rows)
    if (r.hessian_ok) {  // (never for a row without a result)
      r.proximal_smallest_eigenvalue = 2.0 + r.mu * r.hessian.smallest.front();
      r.hessian.positive_definite = r.proximal_smallest_eigenvalue > 0;
    }
  return rows;
}

}  // namespace glass
