#include "solvers/newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace glass {

Result<NewtonSolver> NewtonSolver::Create(const MatrixX3d& V, const MatrixX3i& F,
                                          const std::vector<int>& fixed, WeightType weights) {
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(V, F, fixed, weights);
  if (!lg.ok()) return lg.status();
  NewtonSolver s;
  s.energy_ = std::make_unique<ArapEnergy>(V, F, weights);
  s.cons_ = ConstraintSet::Build(s.energy_->topology(), fixed);
  s.assembler_ = std::make_unique<BlockSparseAssembler>(
      s.energy_->MakeHessianAssembler(s.cons_.free_slot, static_cast<int>(s.cons_.free.size())));
  s.cholesky_ = std::make_unique<SparseCholesky>();
  s.local_global_ = std::make_unique<LocalGlobalSolver>(std::move(lg).value());
  return s;
}

Status NewtonSolver::FactorHessian(const MatrixX3d& X, PsdMode mode, bool shift_until_pd) {
  ArapHessianOptions o;
  o.psd = mode;
  energy_->AssembleHessian(X, o, assembler_.get());
  Eigen::SparseMatrix<double>& H = assembler_->matrix();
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
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  const ArapEnergy& E = *energy_;
  const int n = E.num_vertices();
  rep.status = ApplyConstraints(cons_.fixed, targets, X, n);
  if (!rep.status.ok()) return rep;

  // Anderson-accelerated local-global steps; returns false on a hard failure (in rep.status).
  // Burst length doubles after every indefinite exact Hessian (reset when one factorises), so
  // far from the minimum the expensive failed factorisations stay a small share of the time.
  int burst_length = options.local_global_burst;
  auto burst = [&](double tolerance) {
    LocalGlobalOptions lgo;
    lgo.max_iterations = burst_length;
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
  if (options.local_global_burst > 0 && !burst(std::max(options.tolerance, 1e-4))) return rep;

  const std::vector<int>& free = cons_.free;
  const int nf = static_cast<int>(free.size());
  MatrixX3d grad;
  double energy = E.Gradient(*X, &grad);
  if (options.record_energies) rep.energies.push_back(energy);
  Eigen::MatrixXd g(3 * nf, 1), d;
  MatrixX3d trial;
  bool converged = nf == 0 || energy == 0.0;
  while (!converged && rep.iterations < options.max_iterations) {
    Status st;
    switch (options.hessian) {
      case NewtonOptions::Hessian::kProjected:
        st = FactorHessian(*X, options.psd, true);
        break;
      case NewtonOptions::Hessian::kExact:
        st = FactorHessian(*X, PsdMode::kNone, true);
        break;
      case NewtonOptions::Hessian::kHybrid:
        st = FactorHessian(*X, PsdMode::kNone, false);
        if (st.ok()) burst_length = options.local_global_burst;
        if (st.code() == StatusCode::kNotPositiveDefinite) {
          if (options.local_global_burst > 0) {
            // A full burst (its tolerance is ~0): local-global's own stopping test reads a slow
            // linear phase as convergence, which says nothing about the distance to the minimum.
            const double before = energy;
            if (!burst(1e-15)) return rep;
            burst_length = std::min(2 * burst_length, 100 * options.local_global_burst);
            energy = E.Gradient(*X, &grad);
            if (options.record_energies) rep.energies.push_back(energy);
            // Progress: try the exact Hessian again. Stalled: a PSD-modified step below.
            if (before - energy >= options.tolerance * before) continue;
          }
          st = FactorHessian(*X, options.psd, true);
        }
        break;
    }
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
      // No decrease along a descent direction: E is at its minimum to round-off.
      converged = true;
      break;
    }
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
                        "Newton: not converged after " + std::to_string(rep.iterations) + " steps");
  rep.energy = energy;
  rep.relative_energy = energy / E.rest_norm();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

}  // namespace glass
