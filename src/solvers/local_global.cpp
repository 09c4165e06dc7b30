#include "solvers/local_global.h"

#include <Eigen/QR>
#include <chrono>
#include <cmath>
#include <functional>

#include "common/format.h"
#include "solvers/anderson.h"

namespace glass {

Result<LocalGlobalSolver> LocalGlobalSolver::Create(const MatrixX3d& V, const MatrixX3i& F,
                                                    const std::vector<int>& fixed,
                                                    WeightType weights) {
  const int n = static_cast<int>(V.rows());
  GLASS_RETURN_IF_ERROR(ValidateConstraints(n, fixed, nullptr));
  // Indices and finiteness only: a degenerate triangle of a seed stays a numerical outcome of the
  // solve (the run's results were measured that way); CheckRestMesh is the commands' check.
  GLASS_RETURN_IF_ERROR(CheckMeshIndices(V, F, "rest mesh"));
  LocalGlobalSolver s;
  s.energy_ = std::make_unique<ArapEnergy>(V, F, weights);
  s.cons_ = ConstraintSet::Build(s.energy_->topology(), fixed);
  const std::vector<int>& free_slot = s.cons_.free_slot;
  std::vector<int> constrained_slot(n, -1);
  for (size_t k = 0; k < s.cons_.constrained.size(); ++k)
    constrained_slot[s.cons_.constrained[k]] = static_cast<int>(k);

  // Global step matrix: ∂E/∂x = 0 ⇔ Σ_j (w_ij + w_ji)(x_i − x_j) = b_i, i.e. 2L x = b with L the
  // weighted Laplacian of geometry.h.
  const Eigen::SparseMatrix<double> A =
      2.0 * WeightedLaplacian(s.energy_->topology(), s.energy_->weights());
  std::vector<Eigen::Triplet<double>> tff, tfc;
  for (int c = 0; c < A.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) {
      const int r = static_cast<int>(it.row());
      if (free_slot[r] < 0) continue;
      if (free_slot[c] >= 0)
        tff.emplace_back(free_slot[r], free_slot[c], it.value());
      else
        tfc.emplace_back(free_slot[r], constrained_slot[c], it.value());
    }
  const int nf = static_cast<int>(s.cons_.free.size());
  Eigen::SparseMatrix<double> A_ff(nf, nf);
  A_ff.setFromTriplets(tff.begin(), tff.end());
  s.A_ff_rows_ = A_ff;
  s.A_fc_.resize(nf, static_cast<int>(s.cons_.constrained.size()));
  s.A_fc_.setFromTriplets(tfc.begin(), tfc.end());
  // Simplicial: factorised once, then solved with 3 right-hand sides every iteration, where the
  // simplicial solve is ~2.5× faster than the supernodal one; nested dissection, whose slower
  // analysis is paid once, for the smaller factor every iteration reads (bench_solvers).
  s.cholesky_ = std::make_unique<SparseCholesky>(CholeskyMethod::kSimplicial,
                                                 CholeskyOrdering::kNestedDissection);
  if (nf > 0) {
    Status st = s.cholesky_->Factorize(A_ff);
    if (!st.ok())
      return Status(st.code(),
                    "local-global: global step matrix cannot be factorised: " + st.message());
  }
  return s;
}

void LocalGlobalSolver::GlobalRhs(const ArapEnergy::Rotations& R, Eigen::MatrixXd* rhs) const {
  const ArapEnergy& E = *energy_;
  const int nf = static_cast<int>(cons_.free.size());
  *rhs = rhs_constant_;
  Eigen::MatrixXd& b = *rhs;
#pragma omp parallel for schedule(static)
  for (int r = 0; r < nf; ++r) {
    const int i = cons_.free[r];
    b.row(r) += E.GlobalStepRhs(R, i).transpose();
  }
}

double LocalGlobalSolver::RhsAndGradientNorm(const ArapEnergy::Rotations& R,
                                             const Eigen::MatrixXd& u, Eigen::MatrixXd* rhs) {
  const ArapEnergy& E = *energy_;
  const int nf = static_cast<int>(cons_.free.size());
  rhs->resize(nf, 3);
  residual_.resize(nf, 3);
  // Row r of A_ff u is summed over the columns in increasing order, as the column-major product
  // A_ff_ * u would sum it: the same bits, in one pass instead of one per column.
#pragma omp parallel for schedule(static)
  for (int r = 0; r < nf; ++r) {
    const Eigen::Vector3d b = rhs_constant_.row(r).transpose() + E.GlobalStepRhs(R, cons_.free[r]);
    double a0 = 0.0, a1 = 0.0, a2 = 0.0;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A_ff_rows_, r); it; ++it) {
      const int c = static_cast<int>(it.col());
      a0 += it.value() * u(c, 0);
      a1 += it.value() * u(c, 1);
      a2 += it.value() * u(c, 2);
    }
    rhs->row(r) = b.transpose();
    residual_(r, 0) = a0 - b(0);
    residual_(r, 1) = a1 - b(1);
    residual_(r, 2) = a2 - b(2);
  }
  return 2.0 * residual_.norm();
}

Status LocalGlobalSolver::GlobalStep(const ArapEnergy::Rotations& R, Eigen::MatrixXd* free,
                                     const Eigen::MatrixXd* rhs) {
  if (rhs) return cholesky_->Solve(*rhs, free);
  Eigen::MatrixXd b;
  GlobalRhs(R, &b);
  return cholesky_->Solve(b, free);
}

bool LocalGlobalNeedsValues(const LocalGlobalOptions& options) {
  return options.anderson_depth > 0 || options.stop != StopRule::kGradient ||
         options.record_energies;
}

bool RunLocalGlobalLoop(const std::function<double(const Eigen::MatrixXd&, bool)>& objective,
                        const std::function<Status(Eigen::MatrixXd*)>& global_step,
                        const std::function<double(const Eigen::MatrixXd&)>& gradient_norm,
                        double gradient_scale, const LocalGlobalOptions& options,
                        Eigen::MatrixXd* u, double* energy, SolveReport* rep) {
  AndersonAccelerator anderson(options.anderson_depth, options.anderson_least_squares);
  const bool accelerate = options.anderson_depth > 0;
  const bool by_gradient = options.stop == StopRule::kGradient;
  const bool values = LocalGlobalNeedsValues(options);
  rep->gradient_scale = gradient_scale;
  if (gradient_norm) rep->initial_gradient_norm = rep->gradient_norm = gradient_norm(*u);
  if (u->size() == 0) return true;
  if (by_gradient) {
    if (!gradient_norm) {
      rep->status = InvalidArgument("local-global: the gradient stop rule needs the gradient");
      return false;
    }
    if (rep->gradient_norm <=
        GradientThreshold(options.tolerance, rep->initial_gradient_norm, gradient_scale))
      return true;
  }
  Eigen::MatrixXd g(u->rows(), u->cols()), accelerated;
  bool converged = false;  // by the change rule (the gradient rule returns where it holds)
  while (rep->iterations < options.max_iterations) {
    Status st = global_step(&g);
    if (!st.ok()) {
      rep->status = st;
      return false;
    }
    ++rep->iterations;
    // The new iterate: the plain step g, or Anderson's point; it is swapped into *u (the old
    // iterate's storage becomes the next step's output).
    Eigen::MatrixXd* next = &g;
    if (accelerate) {
      const Eigen::Map<const Eigen::VectorXd> gv(g.data(), g.size()), uv(u->data(), u->size());
      const Eigen::VectorXd a = anderson.Step(uv, gv);
      accelerated = Eigen::Map<const Eigen::MatrixXd>(a.data(), g.rows(), g.cols());
      next = &accelerated;
    }
    double e_next = objective(*next, values);
    if (accelerate && options.anderson_safeguard && !(e_next <= *energy)) {
      // The accelerated point did not lower the objective: take the plain step (a descent step
      // of the local-global iteration) and restart the history.
      next = &g;
      e_next = objective(g, true);
      anderson.Reset();
    }
    const double change = *energy > 0 ? (*energy - e_next) / *energy : 0.0;
    u->swap(*next);
    if (values) *energy = e_next;
    if (options.record_energies) rep->energies.push_back(e_next);
    if (values && !std::isfinite(e_next)) {
      rep->status = Status(StatusCode::kNumericalError, "local-global: energy became non-finite");
      return false;
    }
    if (by_gradient) {
      rep->gradient_norm = gradient_norm(*u);
      if (!std::isfinite(rep->gradient_norm)) {
        rep->status =
            Status(StatusCode::kNumericalError, "local-global: gradient became non-finite");
        return false;
      }
      if (rep->gradient_norm <=
          GradientThreshold(options.tolerance, rep->initial_gradient_norm, gradient_scale))
        return true;
    } else if (std::abs(change) < options.tolerance) {
      converged = true;
      break;
    }
  }
  // The change rule measures the gradient once, at the end (*u is the latest objective call's).
  if (gradient_norm && !by_gradient) rep->gradient_norm = gradient_norm(*u);
  return converged;
}

Status LocalGlobalOptions::Validate() const {
  if (max_iterations < 0) return InvalidArgument("local-global: max_iterations must be >= 0");
  if (!(tolerance >= 0) || !std::isfinite(tolerance))
    return InvalidArgument("local-global: tolerance must be finite and >= 0");
  if (anderson_depth < 0 || anderson_depth > kMaxAndersonDepth)
    return InvalidArgument("local-global: anderson_depth = " + std::to_string(anderson_depth) +
                           ": must be in [0, " + std::to_string(kMaxAndersonDepth) + "]");
  return Status::Ok();
}

SolveReport LocalGlobalSolver::Solve(const MatrixX3d& targets, MatrixX3d* X,
                                     const LocalGlobalOptions& options,
                                     const ArapEnergy::Rotations* initial_rotations) {
  const auto t0 = std::chrono::steady_clock::now();
  SolveReport rep;
  rep.status = options.Validate();
  if (!rep.status.ok()) return rep;
  const ArapEnergy& E = *energy_;
  const int n = E.num_vertices();
  rep.status = ApplyConstraints(cons_.fixed, targets, X, n);
  if (!rep.status.ok()) return rep;
  Eigen::MatrixXd xc(cons_.constrained.size(), 3);
  for (size_t k = 0; k < cons_.constrained.size(); ++k) xc.row(k) = X->row(cons_.constrained[k]);
  rhs_constant_ = -(A_fc_ * xc);

  const int nf = static_cast<int>(cons_.free.size());
  auto scatter = [&](const Eigen::MatrixXd& u) {
    for (int r = 0; r < nf; ++r) X->row(cons_.free[r]) = u.row(r);
  };
  Eigen::MatrixXd u(nf, 3);
  ArapEnergy::Rotations R;
  if (initial_rotations && static_cast<int>(initial_rotations->size()) == n && nf > 0) {
    R = *initial_rotations;
    rep.status = GlobalStep(R, &u);
    if (!rep.status.ok()) return rep;
    scatter(u);
  }
  for (int r = 0; r < nf; ++r) u.row(r) = X->row(cons_.free[r]);
  double energy = E.Value(*X, &R, true);
  if (options.record_energies) rep.energies.push_back(energy);

  // The right-hand side of the rotations R, valid until the next objective call refits them;
  // the gradient test computes it and the next global step reuses it.
  Eigen::MatrixXd rhs;
  bool rhs_valid = false;
  auto objective = [&](const Eigen::MatrixXd& v, bool value) {
    scatter(v);
    rhs_valid = false;
    if (value) return E.Value(*X, &R, true);
    E.FitRotations(*X, &R, true);
    return 0.0;
  };
  auto global = [&](Eigen::MatrixXd* g) { return GlobalStep(R, g, rhs_valid ? &rhs : nullptr); };
  // The exact gradient at the pose of the latest objective call (its rotations are R): on the
  // free rows ∇E = 2(A_ff u − rhs(R)) (the global step's residual; geometry.h's L, A = 2L).
  auto gradient_norm = [&](const Eigen::MatrixXd& v) {
    rhs_valid = true;
    return RhsAndGradientNorm(R, v, &rhs);
  };
  const bool converged = RunLocalGlobalLoop(objective, global, gradient_norm, E.gradient_scale(),
                                            options, &u, &energy, &rep);
  scatter(u);
  // Without values in the loop, E at the result from the rotations fitted there (the bits
  // Value would give).
  if (!LocalGlobalNeedsValues(options) && rep.iterations > 0) energy = E.EnergyWithRotations(*X, R);
  if (rep.status.ok() && !converged)
    rep.status =
        Status(StatusCode::kNoConvergence,
               "local-global: " +
                   std::string(options.stop == StopRule::kGradient
                                   ? "relative gradient " + FormatShort(rep.relative_gradient())
                                   : "relative energy change") +
                   " still above " + FormatShort(options.tolerance) + " after " +
                   std::to_string(rep.iterations) + " iterations");
  rep.energy = energy;
  rep.relative_energy = energy / E.rest_norm();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rep;
}

SolveReport ArapDeform(const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& fixed,
                       const MatrixX3d& targets, MatrixX3d* X, const LocalGlobalOptions& options) {
  Result<LocalGlobalSolver> solver = LocalGlobalSolver::Create(V, F, fixed);
  if (!solver.ok()) {
    SolveReport rep;
    rep.status = solver.status();
    return rep;
  }
  if (X->rows() != V.rows()) *X = V;
  return solver->Solve(targets, X, options);
}

}  // namespace glass
