#include "solvers/newton.h"

#include <chrono>
#include <algorithm>
#include <cmath>

namespace glass {

Result<NewtonSolver> NewtonSolver::Create(const MatrixX3d& V, const MatrixX3i& F,
                                          const std::vector<int>& fixed, WeightType weights) {
  GLASS_RETURN_IF_ERROR(ValidateConstraints(static_cast<int>(V.rows()), fixed, nullptr));
  if (!V.allFinite()) return InvalidArgument("rest positions contain NaN or Inf");
  NewtonSolver s;
  s.energy_ = std::make_unique<ArapEnergy>(V, F, weights);
  s.cons_ = ConstraintSet::Build(s.energy_->topology(), fixed);
  s.assembler_ = std::make_unique<BlockSparseAssembler>(s.energy_->MakeHessianAssembler(
      s.cons_.free_slot, static_cast<int>(s.cons_.free.size())));
  s.cholesky_ = std::make_unique<SparseCholesky>();
  s.F_ = F;
  s.weights_ = weights;
  return s;
}

SolveReport NewtonSolver::Solve(const MatrixX3d& targets, MatrixX3d* X,
                                const NewtonOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  const ArapEnergy& E = *energy_;
  const int n = E.num_vertices();
  if (X->rows() != n || X->cols() != 3) {
    rep.status = InvalidArgument("initial guess has " + std::to_string(X->rows()) +
                                 " rows, mesh has " + std::to_string(n) + " vertices");
    return rep;
  }
  rep.status = ValidateConstraints(n, cons_.fixed, &targets);
  if (rep.status.ok() && !X->allFinite())
    rep.status = InvalidArgument("initial guess contains NaN or Inf");
  if (!rep.status.ok()) return rep;
  for (size_t k = 0; k < cons_.fixed.size(); ++k) X->row(cons_.fixed[k]) = targets.row(k);

  if (options.local_global_warmup > 0) {
    if (!warmup_) {
      Result<LocalGlobalSolver> lg =
          LocalGlobalSolver::Create(E.rest(), F_, cons_.fixed, weights_);
      if (!lg.ok()) {
        rep.status = lg.status();
        return rep;
      }
      warmup_ = std::make_unique<LocalGlobalSolver>(std::move(lg).value());
    }
    LocalGlobalOptions lgo;
    lgo.max_iterations = options.local_global_warmup;
    lgo.tolerance = std::max(options.tolerance, 1e-4);
    lgo.anderson_depth = 5;
    const SolveReport w = warmup_->Solve(targets, X, lgo);
    if (!w.status.ok() && w.status.code() != StatusCode::kNoConvergence) {
      rep.status = w.status;
      return rep;
    }
    rep.iterations = 0;
  }

  const std::vector<int>& free = cons_.free;
  const int nf = static_cast<int>(free.size());
  ArapHessianOptions hopt;
  bool use_exact = false;
  MatrixX3d grad;
  double energy = E.Gradient(*X, &grad);
  if (options.record_energies) rep.energies.push_back(energy);
  Eigen::MatrixXd g(3 * nf, 1), d;
  MatrixX3d trial;
  bool converged = nf == 0 || energy == 0.0;
  while (!converged && rep.iterations < options.max_iterations) {
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) g(3 * r + c, 0) = grad(free[r], c);
    Eigen::SparseMatrix<double>& H = assembler_->matrix();
    Status st(StatusCode::kNotPositiveDefinite, "");
    const bool try_exact = options.hessian == NewtonOptions::Hessian::kExact ||
                           (options.hessian == NewtonOptions::Hessian::kAdaptive && use_exact);
    if (try_exact) {
      hopt.project_psd = false;
      E.AssembleHessian(*X, hopt, assembler_.get());
      st = cholesky_->Factorize(H);
    }
    if (!st.ok() && st.code() == StatusCode::kNotPositiveDefinite &&
        options.hessian != NewtonOptions::Hessian::kExact) {
      hopt.project_psd = true;
      E.AssembleHessian(*X, hopt, assembler_.get());
      st = cholesky_->Factorize(H);
    }
    // Levenberg-style shift if the Hessian is still singular or indefinite.
    double shift = 0.0;
    const double diag_scale = H.diagonal().cwiseAbs().mean();
    for (int attempt = 0; !st.ok() && st.code() == StatusCode::kNotPositiveDefinite && attempt < 30;
         ++attempt) {
      const double next = shift == 0.0 ? 1e-10 * diag_scale : 10.0 * shift;
      for (int k = 0; k < H.rows(); ++k) H.coeffRef(k, k) += next - shift;
      shift = next;
      st = cholesky_->Factorize(H);
    }
    if (st.ok()) st = cholesky_->Solve(-g, &d);
    if (!st.ok()) {
      rep.status = Status(st.code(), "Newton: " + st.message());
      break;
    }
    ++rep.iterations;
    double slope = g.col(0).dot(d.col(0));
    if (!(slope < 0)) {  // not a descent direction (round-off): fall back to steepest descent
      d = -g / diag_scale;
      slope = g.col(0).dot(d.col(0));
    }
    // Backtracking (Armijo) line search from the full Newton step.
    double t = 1.0, e_trial = energy;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      trial = *X;
      for (int r = 0; r < nf; ++r)
        for (int c = 0; c < 3; ++c) trial(free[r], c) += t * d(3 * r + c, 0);
      e_trial = E.Value(trial);
      if (e_trial <= energy + 1e-4 * t * slope) {
        accepted = true;
        break;
      }
      t *= 0.5;
    }
    if (!accepted) {
      // No decrease along a descent direction: round-off level, E is at its minimum.
      converged = true;
      break;
    }
    if (t == 1.0) use_exact = true;
    const double change = (energy - e_trial) / energy;
    const double predicted = -0.5 * slope;
    *X = trial;
    energy = E.Gradient(*X, &grad);
    if (options.record_energies) rep.energies.push_back(energy);
    if (!std::isfinite(energy)) {
      rep.status = Status(StatusCode::kNumericalError, "Newton: energy became non-finite");
      break;
    }
    if (change < options.tolerance || predicted < options.tolerance * energy) converged = true;
  }
  if (rep.status.ok() && !converged)
    rep.status = Status(StatusCode::kNoConvergence,
                        "Newton: not converged after " + std::to_string(rep.iterations) +
                            " iterations");
  rep.energy = energy;
  rep.relative_energy = energy / E.rest_norm();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace glass
