// Benchmarks of the Ceres / projection / decimation / transfer issue.
//
//   build/bench/bench_resolution                     (uses ../shared/data where present)
//
// Setup (mesh loading, decimation, factorisation where not measured) is outside the timed loops.
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <array>
#include <filesystem>
#include <map>
#include <memory>

#include "io/dataset.h"
#include "resolution/decimate.h"
#include "resolution/transfer.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "solvers/ceres_arap.h"
#include "solvers/constraints.h"
#include "solvers/newton.h"
#include "solvers/projection.h"

namespace glass {
namespace {

std::string SharedData() {
  for (const char* p : {"../shared/data", "../../shared/data", "../../../shared/data"})
    if (std::filesystem::is_directory(p)) return p;
  return "";
}

// Bent tube with Ceres: jacobian 0 analytic / 1 autodiff; linear 0 sparse Schur, 1 sparse normal
// Cholesky, 2 iterative Schur. Includes the local-global warm-up and the problem construction.
void BM_CeresTube(benchmark::State& state) {
  const DeformationProblem p = BentTubeProblem();
  CeresArapOptions o;
  o.jacobian = state.range(0) ? CeresArapOptions::Jacobian::kAutodiff
                              : CeresArapOptions::Jacobian::kAnalytic;
  o.linear = static_cast<CeresArapOptions::Linear>(state.range(1));
  SolveReport r;
  for (auto _ : state) {
    state.PauseTiming();
    Result<CeresArapSolver> s = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
    MatrixX3d X = p.initial;
    state.ResumeTiming();
    r = s->Solve(p.targets, &X, o);
  }
  static const char* kLin[] = {"sparse-schur", "sparse-normal-cholesky", "iterative-schur"};
  state.SetLabel(std::string(state.range(0) ? "autodiff " : "analytic ") + kLin[state.range(1)]);
  state.counters["lm_iterations"] = r.iterations;
  state.counters["lg_iterations"] = r.inner_iterations;
  state.counters["energy"] = r.energy;
}

// LM alone from the local-global warm-up's end state is what the warm-up buys; this measures LM
// from a short warm-up (20 accelerated local-global steps), capped at 30 LM iterations.
void BM_CeresTubeShortWarmup(benchmark::State& state) {
  const DeformationProblem p = BentTubeProblem();
  Result<CeresArapSolver> s = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  CeresArapOptions o;
  o.local_global_warmup = 20;
  o.max_iterations = 30;
  o.jacobian = state.range(0) ? CeresArapOptions::Jacobian::kAutodiff
                              : CeresArapOptions::Jacobian::kAnalytic;
  state.SetLabel(state.range(0) ? "autodiff" : "analytic");
  SolveReport r;
  for (auto _ : state) {
    MatrixX3d X = p.initial;
    r = s->Solve(p.targets, &X, o);
  }
  state.counters["lm_iterations"] = r.iterations;
  state.counters["energy"] = r.energy;
}

// LM from the plain start (no local-global warm-up) on the bent tube to a relative gradient of
// 1e-8, beside Newton's solve of the same problem: range 0 = 0 the joint formulation (positions
// and quaternions, analytic, iterative Schur; Ceres' own stop), 1 the reduced one (rotations
// eliminated, sparse normal Cholesky, gradient stop), 2 Newton (NewtonSolver, default options).
void BM_TubeFromPlainStart(benchmark::State& state) {
  const DeformationProblem p = BentTubeProblem();
  const int which = static_cast<int>(state.range(0));
  Result<CeresArapSolver> cs = CeresArapSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  CeresArapOptions o;
  o.local_global_warmup = 0;
  o.max_iterations = 200;
  o.gradient_tolerance = 1e-8;
  o.threads = omp_get_max_threads();  // as many as OMP_NUM_THREADS gives Newton
  // 1: reduced LM on the Gauss–Newton matrix; 7: reduced LM on the rings' PSD-projected exact
  // Hessians (the default reduced model).
  o.formulation = which == 1 || which == 7 ? CeresArapOptions::Formulation::kReduced
                                           : CeresArapOptions::Formulation::kJoint;
  o.reduced_model = which == 7 ? CeresArapOptions::ReducedModel::kProjectedHessian
                               : CeresArapOptions::ReducedModel::kGaussNewton;
  // 5, 6: joint LM with inner iterations (rotations re-fitted after each step), Ceres' default
  // inner tolerance / always.
  if (which == 5 || which == 6) {
    o.inner_iterations = true;
    o.inner_iteration_tolerance = which == 5 ? 1e-3 : 0.0;
  }
  NewtonOptions no;
  no.tolerance = 1e-8;
  // 3, 4: second-order steps alone from the plain start (no local-global bursts), what any LM
  // with an exact or PSD-projected Gauss–Newton matrix could at best do per iteration.
  if (which == 3 || which == 4) {
    no.local_global_burst = 0;
    no.max_iterations = 500;
    no.hessian = which == 3 ? NewtonOptions::Hessian::kProjected : NewtonOptions::Hessian::kExact;
  }
  SolveReport r;
  for (auto _ : state) {
    MatrixX3d X = p.initial;
    r = which >= 2 && which <= 4 ? nt->Solve(p.targets, &X, no) : cs->Solve(p.targets, &X, o);
  }
  static const char* kNames[] = {"Ceres joint LM",
                                 "Ceres reduced LM",
                                 "Newton",
                                 "Newton projected, no bursts",
                                 "Newton exact+shift, no bursts",
                                 "Ceres joint LM + inner iterations",
                                 "Ceres joint LM + inner iterations always",
                                 "Ceres reduced LM, projected Hessian"};
  state.SetLabel(std::string(kNames[which]) +
                 (r.status.ok() ? "" : " [" + r.status.message() + "]"));
  state.counters["iterations"] = r.iterations;
  state.counters["inner"] = r.inner_iterations;
  state.counters["rel_energy"] = r.relative_energy;
  state.counters["rel_gradient"] = r.relative_gradient();
}

// Issue 16's "exact Hessian as a custom evaluation", priced. Ceres' LM only ever forms JᵀJ, so the
// exact reduced Hessian H (positive definite at the tube's Newton minimum) can reach it only as a
// Jacobian with JᵀJ = H: the transposed Cholesky factor, J = LᵀP (one residual row per column of
// L; with ρ = L⁻¹P g the model ½‖ρ + Jδ‖² is Newton's). Rebuilding that J at every new point is
// one factorisation (Newton's whole step); this measures what Ceres then adds per LM iteration:
// the evaluation of the 1-row blocks, JᵀJ and its sparse normal Cholesky factorisation
// (SuiteSparse), from Ceres' own timers. Setup (Newton solve, Hessian, Eigen's simplicial AMD
// factor, problem construction) is outside the timing.
class FixedRowCost : public ceres::CostFunction {
 public:
  // One residual value and, per parameter block, its three Jacobian entries.
  FixedRowCost(double residual, std::vector<std::array<double, 3>> rows)
      : residual_(residual), rows_(std::move(rows)) {
    set_num_residuals(1);
    for (size_t b = 0; b < rows_.size(); ++b) mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    residual[0] = residual_;
    for (size_t b = 0; b < rows_.size(); ++b)
      residual[0] += rows_[b][0] * x[b][0] + rows_[b][1] * x[b][1] + rows_[b][2] * x[b][2];
    if (jacobians)
      for (size_t b = 0; b < rows_.size(); ++b)
        if (jacobians[b]) std::copy(rows_[b].begin(), rows_[b].end(), jacobians[b]);
    return true;
  }

 private:
  double residual_;
  std::vector<std::array<double, 3>> rows_;
};

void BM_CeresCholeskyRootIteration(benchmark::State& state) {
  const DeformationProblem p = BentTubeProblem();
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  MatrixX3d X = p.initial;
  NewtonOptions no;
  no.tolerance = 1e-8;
  if (!nt->Solve(p.targets, &X, no).status.ok()) return state.SkipWithError("Newton failed");
  const ArapEnergy& E = nt->energy();
  const ConstraintSet cs = ConstraintSet::Build(E.topology(), p.fixed);
  const int nf = static_cast<int>(cs.free.size());
  BlockSparseAssembler a = E.MakeHessianAssembler(cs.free_slot, nf);
  E.AssembleHessian(X, ArapHessianOptions{}, &a);
  const Eigen::SparseMatrix<double> H = 0.5 * a.matrix();  // Ceres' cost is ½E
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> llt(H);
  if (llt.info() != Eigen::Success) return state.SkipWithError("H not positive definite");
  const Eigen::SparseMatrix<double> Lm = llt.matrixL();
  // J = Lᵀ P, so JᵀJ = Pᵀ L Lᵀ P = H; row k of J holds column k of L.
  Eigen::SparseMatrix<double, Eigen::RowMajor> J =
      Eigen::SparseMatrix<double>(Lm.transpose()) * llt.permutationP();
  const double check = (Eigen::SparseMatrix<double>(J.transpose() * J) - H).norm() / H.norm();
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  std::vector<double> x(3 * nf, 0.0);
  for (int b = 0; b < nf; ++b) problem.AddParameterBlock(&x[3 * b], 3);
  Eigen::VectorXd rho = Eigen::VectorXd::Ones(J.rows());  // any residual: the cost is timed
  long long stored = 0;
  for (int k = 0; k < J.outerSize(); ++k) {
    std::map<int, std::array<double, 3>> by_block;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(J, k); it; ++it)
      by_block.try_emplace(it.col() / 3, std::array<double, 3>{0, 0, 0})
          .first->second[it.col() % 3] = it.value();
    std::vector<double*> blocks;
    std::vector<std::array<double, 3>> rows;
    for (const auto& [b, r] : by_block) {
      blocks.push_back(&x[3 * b]);
      rows.push_back(r);
    }
    stored += 3 * static_cast<long long>(rows.size());
    problem.AddResidualBlock(new FixedRowCost(rho[k], std::move(rows)), nullptr, blocks);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  so.max_num_iterations = 3;
  so.num_threads = omp_get_max_threads();
  ceres::Solver::Summary sum;
  for (auto _ : state) {
    std::fill(x.begin(), x.end(), 0.0);
    ceres::Solve(so, &problem, &sum);
  }
  const int its = std::max(1, static_cast<int>(sum.iterations.size()) - 1);
  state.counters["nnzL"] = static_cast<double>(Lm.nonZeros());
  state.counters["jacobian_stored"] = static_cast<double>(stored);
  state.counters["JtJ_error"] = check;
  state.counters["lm_iterations"] = its;
  state.counters["s_per_linear_solve"] =
      sum.linear_solver_time_in_seconds / std::max(1, sum.num_linear_solves);
  state.counters["s_per_jacobian"] =
      sum.jacobian_evaluation_time_in_seconds / std::max(1, sum.num_jacobian_evaluations);
  state.counters["s_per_iteration"] =
      (sum.minimizer_time_in_seconds - sum.iterations[0].iteration_time_in_seconds) / its;
  state.SetLabel("tube, J = Cholesky root of the exact Hessian at the minimum");
}

struct ProjectionCase {
  std::string name;
  MatrixX3d W, C;
  MatrixX3i F;
};

// Seed = pose 1 of a dataset, at full resolution or decimated to 1000 vertices; candidate = the
// real next pose (range 1 = 1) or the point on the segment towards it with E_rel = 5e-4, below the
// reject threshold like a GLASS candidate (range 1 = 0).
const ProjectionCase* Case(int which, bool real) {
  static std::map<int, std::unique_ptr<ProjectionCase>> cache;
  const int key = 2 * which + real;
  if (cache.count(key)) return cache[key].get();
  const std::string dir = SharedData();
  if (dir.empty()) return nullptr;
  Result<Dataset> ds = LoadDataset(dir + "/cat-poses");
  if (!ds.ok()) return nullptr;
  auto c = std::make_unique<ProjectionCase>();
  MatrixX3d A = ds->poses[0], B = ds->poses[1];
  c->F = ds->F;
  if (which == 0) {
    DecimationOptions o;
    Result<Decimation> d = DecimateKeepingVertices(ds->mesh(0), o);
    if (!d.ok()) return nullptr;
    A = RestrictToSubset(A, d->to_original);
    B = RestrictToSubset(B, d->to_original);
    c->F = d->low.F;
  }
  c->W = A;
  c->C = B;
  if (!real) {
    const ArapEnergy E(A, c->F);
    double lo = 0, hi = 1;
    for (int it = 0; it < 60; ++it) {
      const double t = 0.5 * (lo + hi);
      (E.RelativeValue(A + t * (B - A)) > 5e-4 ? hi : lo) = t;
    }
    c->C = A + lo * (B - A);
  }
  c->name = std::string("cat ") + (which == 0 ? "1000" : std::to_string(A.rows())) + " vertices, " +
            (real ? "real pose" : "candidate at E_rel 5e-4");
  cache[key] = std::move(c);
  return cache[key].get();
}

// range(0): 0 = 1k vertices, 1 = 7k; range(1): solver; range(2): 1 = real pose as candidate.
void BM_Projection(benchmark::State& state) {
  const ProjectionCase* c = Case(static_cast<int>(state.range(0)), state.range(2) != 0);
  if (!c) {
    state.SkipWithError("needs ../shared/data/cat-poses");
    return;
  }
  ProjectionOptions o;
  // range(1): 0 Newton, 1 local-global, 2 Ceres analytic, 3 Ceres autodiff.
  o.solver = static_cast<ProjectionSolver>(std::min<int64_t>(state.range(1), 2));
  o.ceres_autodiff = state.range(1) == 3;
  o.reject_threshold = 1.0;
  Result<ArapProjector> p = ArapProjector::Create(c->W, c->F, o);
  ProjectionReport r;
  for (auto _ : state) {
    MatrixX3d X;
    r = p->Project(c->C, &X);
  }
  state.SetLabel(
      c->name + ", " + ProjectionSolverName(o.solver) +
      (o.solver == ProjectionSolver::kCeres ? (o.ceres_autodiff ? " autodiff" : " analytic") : ""));
  state.counters["solves"] = r.search_steps;
  state.counters["iterations"] = r.solver_iterations;
  state.counters["E_rel"] = r.energy_after;
}

struct TransferCase {
  Mesh rest;
  Decimation dec;
  MatrixX3d low;  // deformed low-res pose
};

// Cube-spheres of ~8k, 15k and 25k vertices (n = 37, 50, 65) decimated to 1000 vertices, the
// deformed pose a smooth twist about z growing with height.
const TransferCase& Transfer(int n) {
  static std::map<int, std::unique_ptr<TransferCase>> cache;
  auto& c = cache[n];
  if (c) return *c;
  c = std::make_unique<TransferCase>();
  c->rest = CubeSphereMesh(n);
  DecimationOptions o;
  c->dec = *DecimateKeepingVertices(c->rest, o);
  MatrixX3d B = c->rest.V;
  for (Eigen::Index i = 0; i < B.rows(); ++i) {
    const double s = 0.5 * (B(i, 2) + 1.0);
    B.row(i) =
        B.row(i) *
        Eigen::AngleAxisd(0.8 * s * s, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose();
  }
  c->low = RestrictToSubset(B, c->dec.to_original);
  return *c;
}

void BM_TransferFactorize(benchmark::State& state) {
  const TransferCase& c = Transfer(static_cast<int>(state.range(0)));
  for (auto _ : state)
    benchmark::DoNotOptimize(HighResTransfer::Create(c.rest, c.dec.to_original, c.dec.low.F));
  state.SetLabel(std::to_string(c.rest.V.rows()) + " vertices");
}

void BM_TransferPerShape(benchmark::State& state) {
  const TransferCase& c = Transfer(static_cast<int>(state.range(0)));
  Result<HighResTransfer> t = HighResTransfer::Create(c.rest, c.dec.to_original, c.dec.low.F);
  SolveReport r;
  for (auto _ : state) {
    MatrixX3d high;
    r = t->Transfer(c.low, &high);
  }
  state.SetLabel(std::to_string(c.rest.V.rows()) + " vertices");
  state.counters["iterations"] = r.iterations;
}

void BM_Decimate(benchmark::State& state) {
  const Mesh m = CubeSphereMesh(static_cast<int>(state.range(0)));
  DecimationOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(DecimateKeepingVertices(m, o));
  state.SetLabel(std::to_string(m.V.rows()) + " -> 1000 vertices");
}

BENCHMARK(BM_CeresTube)
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_CeresTubeShortWarmup)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_CeresCholeskyRootIteration)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_TubeFromPlainStart)->DenseRange(0, 7)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Projection)
    ->ArgsProduct({{0}, {0, 1, 2, 3}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_Projection)
    ->ArgsProduct({{1}, {0, 1, 2, 3}, {0}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_TransferFactorize)->Arg(37)->Arg(50)->Arg(65)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TransferPerShape)->Arg(37)->Arg(50)->Arg(65)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Decimate)->Arg(37)->Arg(65)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace glass

BENCHMARK_MAIN();
