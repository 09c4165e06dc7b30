#include "solvers/newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "common/format.h"

namespace glass {

Result<NewtonSolver> NewtonSolver::Create(const MatrixX3d& V, const MatrixX3i& F,
                                          const std::vector<int>& fixed, WeightType weights) {
  GLASS_RETURN_IF_ERROR(ValidateConstraints(static_cast<int>(V.rows()), fixed, nullptr));
  if (!V.allFinite()) return InvalidArgument("rest positions contain NaN or Inf");
  NewtonSolver s;
  if (!fixed.empty()) {
    Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(V, F, fixed, weights);
    if (!lg.ok()) return lg.status();
    s.local_global_ = std::make_unique<LocalGlobalSolver>(std::move(lg).value());
  }
  s.energy_ = std::make_unique<ArapEnergy>(V, F, weights);
  // Without fixed vertices only the proximal problem is solvable, and it needs no gauge.
  s.cons_ = ConstraintSet::Build(s.energy_->topology(), fixed, /*gauge=*/!fixed.empty());
  s.assembler_ = std::make_unique<BlockSparseAssembler>(
      s.energy_->MakeHessianAssembler(s.cons_.free_slot, static_cast<int>(s.cons_.free.size())));
  s.cholesky_ = std::make_unique<SparseCholesky>();
  return s;
}

Status NewtonSolver::FactorHessian(const MatrixX3d& X, PsdMode mode, bool shift_until_pd,
                                   double lambda) {
  ArapHessianOptions o;
  o.psd = mode;
  energy_->AssembleHessian(X, o, assembler_.get());
  Eigen::SparseMatrix<double>& H = assembler_->matrix();
  if (lambda > 0)
    for (int k = 0; k < H.rows(); ++k) H.coeffRef(k, k) += 2.0 * lambda;
  Status st = cholesky_->Factorize(H);
  if (!shift_until_pd) return st;
  const double scale = H.diagonal().cwiseAbs().mean();
  double shift = 0.0;
  for (int attempt = 0; st.code() == StatusCode::kNotPositiveDefinite && attempt < 40; ++attempt) {
    const double next = shift == 0.0 ? 1e-10 * scale : 4.0 * shift;
    for (int k = 0; k < H.rows(); ++k) H.coeffRef(k, k) += next - shift;
    shift = next;
    st = cholesky_->Factorize(H);
  }
  return st;
}

SolveReport NewtonSolver::Solve(const MatrixX3d& targets, MatrixX3d* X,
                                const NewtonOptions& options) {
  if (!local_global_) {
    SolveReport rep;
    rep.status = InvalidArgument(
        "Newton: no fixed vertices, so the minimum is not unique (any rigid motion); fix some "
        "or solve a proximal problem");
    return rep;
  }
  return Run(targets, nullptr, 0.0, X, options);
}

SolveReport NewtonSolver::SolveProximal(const MatrixX3d& targets, const MatrixX3d& C, double lambda,
                                        MatrixX3d* X, const NewtonOptions& options) {
  if (!(lambda > 0) || !std::isfinite(lambda) || C.rows() != energy_->num_vertices() ||
      !C.allFinite()) {
    SolveReport rep;
    rep.status = InvalidArgument("Newton: the proximal problem needs λ > 0 and a finite #V×3 C");
    return rep;
  }
  return Run(targets, &C, lambda, X, options);
}

Status NewtonOptions::Validate() const {
  if (max_iterations < 0) return InvalidArgument("Newton: max_iterations must be >= 0");
  if (!(tolerance >= 0) || !std::isfinite(tolerance))
    return InvalidArgument("Newton: tolerance must be finite and >= 0");
  if (local_global_burst < 0) return InvalidArgument("Newton: local_global_burst must be >= 0");
  return Status::Ok();
}

SolveReport NewtonSolver::Run(const MatrixX3d& targets, const MatrixX3d* C, double lambda,
                              MatrixX3d* X, const NewtonOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  rep.status = options.Validate();
  if (!rep.status.ok()) return rep;
  const ArapEnergy& E = *energy_;
  const int n = E.num_vertices();
  rep.status = ApplyConstraints(cons_.fixed, targets, X, n);
  if (!rep.status.ok()) return rep;
  // The objective: E, plus λ‖X − C‖² in the proximal problem (its gradient 2λ(X − C)).
  auto value = [&](const MatrixX3d& Y, double* e) {
    *e = E.Value(Y);
    return C ? *e + lambda * (Y - *C).squaredNorm() : *e;
  };
  auto gradient = [&](const MatrixX3d& Y, MatrixX3d* g, double* e) {
    *e = E.Gradient(Y, g);
    if (!C) return *e;
    *g += 2.0 * lambda * (Y - *C);
    return *e + lambda * (Y - *C).squaredNorm();
  };
  const bool bursts = options.local_global_burst > 0 && local_global_ && !C;

  // Anderson-accelerated local-global steps; returns false on a hard failure (in rep.status).
  // Burst length doubles after every indefinite exact Hessian (reset when one factorises), so
  // far from the minimum the expensive failed factorisations stay a small share of the time.
  int burst_length = options.local_global_burst;
  auto burst = [&](double tolerance) {
    LocalGlobalOptions lgo;
    lgo.max_iterations = burst_length;
    lgo.stop = StopRule::kRelativeChange;
    lgo.tolerance = tolerance;
    lgo.anderson_depth = 5;
    const SolveReport r = local_global_->Solve(targets, X, lgo);
    rep.inner_iterations += r.iterations;
    if (!r.status.ok() && r.status.code() != StatusCode::kNoConvergence) {
      rep.status = r.status;
      return false;
    }
    return true;
  };
  const std::vector<int>& free = cons_.free;
  const int nf = static_cast<int>(free.size());
  const bool by_gradient = options.stop == StopRule::kGradient;
  MatrixX3d grad;
  double e_arap = 0;
  double energy = gradient(*X, &grad, &e_arap);  // the objective
  rep.gradient_scale = E.gradient_scale();
  rep.initial_gradient_norm = rep.gradient_norm = FreeGradientNorm(grad, free);
  const double gradient_threshold =
      GradientThreshold(options.tolerance, rep.initial_gradient_norm, rep.gradient_scale);
  // The hybrid's test of whether a burst made progress (a relative energy decrease).
  const double progress = by_gradient ? 1e-6 : options.tolerance;
  if (bursts && !(by_gradient && rep.gradient_norm <= gradient_threshold)) {
    if (!burst(by_gradient ? 1e-4 : std::max(options.tolerance, 1e-4))) return rep;
    energy = gradient(*X, &grad, &e_arap);
    rep.gradient_norm = FreeGradientNorm(grad, free);
  }
  if (options.record_energies) rep.energies.push_back(energy);
  Eigen::MatrixXd g(3 * nf, 1), d;
  MatrixX3d trial;
  bool converged =
      nf == 0 || energy == 0.0 || (by_gradient && rep.gradient_norm <= gradient_threshold);
  while (!converged && rep.iterations < options.max_iterations) {
    Status st;
    switch (options.hessian) {
      case NewtonOptions::Hessian::kProjected:
        st = FactorHessian(*X, options.psd, true, lambda);
        break;
      case NewtonOptions::Hessian::kExact:
        st = FactorHessian(*X, PsdMode::kNone, true, lambda);
        break;
      case NewtonOptions::Hessian::kHybrid:
        st = FactorHessian(*X, PsdMode::kNone, false, lambda);
        if (st.ok()) burst_length = options.local_global_burst;
        if (st.code() == StatusCode::kNotPositiveDefinite) {
          if (bursts) {
            // A full burst (its tolerance is ~0): local-global's own stopping test reads a slow
            // linear phase as convergence, which says nothing about the distance to the minimum.
            const double before = energy;
            if (!burst(1e-15)) return rep;
            burst_length = std::min(2 * burst_length, 100 * options.local_global_burst);
            energy = gradient(*X, &grad, &e_arap);
            rep.gradient_norm = FreeGradientNorm(grad, free);
            if (options.record_energies) rep.energies.push_back(energy);
            if (by_gradient && rep.gradient_norm <= gradient_threshold) {
              converged = true;
              break;  // out of the switch; the loop ends below
            }
            // Progress: try the exact Hessian again. Stalled: a PSD-modified step below.
            if (before - energy >= progress * before) continue;
          }
          st = FactorHessian(*X, options.psd, true, lambda);
        }
        break;
    }
    if (converged) break;
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) g(3 * r + c, 0) = grad(free[r], c);
    if (st.ok()) st = cholesky_->Solve(-g, &d);
    if (!st.ok()) {
      rep.status = Status(st.code(), "Newton: " + st.message());
      break;
    }
    ++rep.iterations;
    double slope = g.col(0).dot(d.col(0));
    if (!(slope < 0)) {  // not a descent direction (round-off): steepest descent instead
      d = -g / assembler_->matrix().diagonal().cwiseAbs().mean();
      slope = g.col(0).dot(d.col(0));
    }
    // Backtracking (Armijo) line search from the full Newton step.
    double t = 1.0, e_trial = energy, e_unused = 0;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls) {
      trial = *X;
      for (int r = 0; r < nf; ++r)
        for (int c = 0; c < 3; ++c) trial(free[r], c) += t * d(3 * r + c, 0);
      e_trial = value(trial, &e_unused);
      if (e_trial <= energy + 1e-4 * t * slope) {
        accepted = true;
        break;
      }
      t *= 0.5;
    }
    if (!accepted) {
      // No decrease along a descent direction: E is at its minimum to round-off. The gradient
      // rule still asks for its threshold (a stall above it is reported, not hidden).
      converged = !by_gradient;
      break;
    }
    const double change = (energy - e_trial) / energy;
    const double predicted = -0.5 * slope;
    *X = trial;
    energy = gradient(*X, &grad, &e_arap);
    if (options.record_energies) rep.energies.push_back(energy);
    if (!std::isfinite(energy)) {
      rep.status = Status(StatusCode::kNumericalError, "Newton: energy became non-finite");
      break;
    }
    rep.gradient_norm = FreeGradientNorm(grad, free);
    if (by_gradient ? rep.gradient_norm <= gradient_threshold
                    : change < options.tolerance || predicted < options.tolerance * energy)
      converged = true;
  }
  if (rep.status.ok() && !converged)
    rep.status =
        Status(StatusCode::kNoConvergence,
               "Newton: not converged after " + std::to_string(rep.iterations) +
                   " steps (relative gradient " + FormatShort(rep.relative_gradient()) + ")");
  rep.energy = C ? e_arap : energy;
  rep.relative_energy = rep.energy / E.rest_norm();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace glass
