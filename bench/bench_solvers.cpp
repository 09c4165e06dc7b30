// Solver benchmarks of the foundation issue: the bent tube (7040 vertices) and cube-spheres of
// ~1.5k, 7k, 25k and 100k vertices with one cap fixed and the other moved.
//
//   OMP_NUM_THREADS=1 taskset -c 0 build/bench/bench_solvers     # and OMP_NUM_THREADS=2
//
// Setup (mesh generation, factorisation where not measured) is outside the timed loops. The
// short tube rows are repeated and also report their minimum ("_min"): on the shared 2-core VM
// the same binary's timings vary by ±20% between runs (CholeskySolve3: 0.40–0.56 ms), and the
// minimum is the time the code takes when nothing else runs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>

#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "solvers/geometry.h"
#include "solvers/local_global.h"
#include "solvers/newton.h"
#include "solvers/sparse_cholesky.h"

namespace glass {
namespace {

// Problem index: 0 = bent tube, 1..4 = spheres.
const DeformationProblem& Problem(int k) {
  static std::map<int, std::unique_ptr<DeformationProblem>> cache;
  auto& p = cache[k];
  if (!p) {
    static const int kSphere[] = {0, 16, 34, 65, 129};
    p = std::make_unique<DeformationProblem>(k == 0 ? BentTubeProblem()
                                                    : SphereCapProblem(kSphere[k]));
  }
  return *p;
}

void Label(benchmark::State& state, const DeformationProblem& p) {
  state.SetLabel(p.name + " (" + std::to_string(p.mesh.V.rows()) + " vertices)");
}

void BM_LocalGlobalPrecompute(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  for (auto _ : state)
    benchmark::DoNotOptimize(LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed));
  Label(state, p);
}

// One plain local-global iteration (rotation fit, right-hand side and gradient test, 3-column
// solve; plain local-global with the gradient rule evaluates E only at the end), averaged over 50
// iterations from the problem's initial guess.
void BM_LocalGlobalIteration(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  LocalGlobalOptions o;
  o.max_iterations = 50;
  o.tolerance = 0;
  for (auto _ : state) {
    state.PauseTiming();
    MatrixX3d X = p.initial;
    state.ResumeTiming();
    const SolveReport r = s->Solve(p.targets, &X, o);
    benchmark::DoNotOptimize(r.energy);
    state.SetIterationTime(r.seconds / r.iterations);
  }
  Label(state, p);
}

void BM_HessianAssembly(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  const bool psd = state.range(1) != 0;
  const ArapEnergy E(p.mesh.V, p.mesh.F);
  ConstraintSet cs = ConstraintSet::Build(E.topology(), p.fixed);
  BlockSparseAssembler a = E.MakeHessianAssembler(cs.free_slot, static_cast<int>(cs.free.size()));
  ArapHessianOptions o;
  o.psd = psd ? PsdMode::kClamp : PsdMode::kNone;
  for (auto _ : state) E.AssembleHessian(p.initial, o, &a);
  Label(state, p);
  state.counters["nnz"] = static_cast<double>(a.matrix().nonZeros());
}

// One Newton iteration from the initial guess: gradient, Hessian, (re)factorisation, solve and
// line search (the symbolic analysis is done once, outside the loop).
void BM_NewtonStep(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  Result<NewtonSolver> s = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  NewtonOptions o;
  o.max_iterations = 1;
  o.local_global_burst = 0;
  o.hessian = NewtonOptions::Hessian::kProjected;
  MatrixX3d X0 = p.initial;
  (void)s->Solve(p.targets, &X0, o);  // symbolic analysis
  for (auto _ : state) {
    state.PauseTiming();
    MatrixX3d X = p.initial;
    state.ResumeTiming();
    benchmark::DoNotOptimize(s->Solve(p.targets, &X, o).energy);
  }
  Label(state, p);
}

// Time to a solver's stop. solver: 0 local-global, 1 local-global with Anderson acceleration
// (depth 5), 2 Newton (with its default local-global warm-up). stop: 0 the exact-gradient rule
// at a relative gradient of 1e-8 (the default rule; convergence.h), 1 the old relative energy
// change below 1e-6. Counters: iterations, the relative energy and gradient reached.
void BM_Solve(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  const int solver = static_cast<int>(state.range(1));
  const bool by_gradient = state.range(2) == 0;
  const StopRule stop = by_gradient ? StopRule::kGradient : StopRule::kRelativeChange;
  const double tol = by_gradient ? 1e-8 : 1e-6;
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  SolveReport r;
  for (auto _ : state) {
    state.PauseTiming();
    MatrixX3d X = p.initial;
    state.ResumeTiming();
    if (solver == 2) {
      NewtonOptions o;
      o.stop = stop;
      o.tolerance = tol;
      r = nt->Solve(p.targets, &X, o);
    } else {
      LocalGlobalOptions o;
      o.stop = stop;
      o.tolerance = tol;
      o.anderson_depth = solver == 1 ? 5 : 0;
      o.max_iterations = 100000;
      r = lg->Solve(p.targets, &X, o);
    }
  }
  static const char* kNames[] = {"local-global", "local-global+Anderson", "Newton"};
  state.SetLabel(p.name + " " + kNames[solver] + (by_gradient ? " gradient 1e-8" : " change 1e-6") +
                 (r.status.ok() ? "" : " [" + r.status.message() + "]"));
  state.counters["iterations"] = r.iterations;
  state.counters["inner"] = r.inner_iterations;
  state.counters["rel_energy"] = r.relative_energy;
  state.counters["rel_gradient"] = r.relative_gradient();
}

// Anderson's depth m on the bent tube, to a relative gradient of 1e-8, by least-squares method
// (second argument: 0 pivoted QR, 1 normal equations).
void BM_AndersonDepth(benchmark::State& state) {
  const DeformationProblem& p = Problem(0);
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  SolveReport r;
  for (auto _ : state) {
    state.PauseTiming();
    MatrixX3d X = p.initial;
    state.ResumeTiming();
    LocalGlobalOptions o;
    o.tolerance = 1e-8;
    o.anderson_depth = static_cast<int>(state.range(0));
    o.anderson_least_squares = state.range(1) == 0 ? AndersonLeastSquares::kPivotedQr
                                                   : AndersonLeastSquares::kNormalEquations;
    o.max_iterations = 100000;
    r = lg->Solve(p.targets, &X, o);
  }
  state.SetLabel("bent-tube Anderson depth " + std::to_string(state.range(0)) +
                 (state.range(1) == 0 ? " pivoted QR" : " normal equations"));
  state.counters["iterations"] = r.iterations;
  state.counters["rel_gradient"] = r.relative_gradient();
}

// 3-column solves with the factor of the tube's global-step matrix, by factor type (range 1: 0
// simplicial, 1 supernodal) and ordering (range 2: 0 AMD, 1 nested dissection).
void BM_CholeskySolve3(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  const bool super = state.range(1) != 0;
  const ArapEnergy E(p.mesh.V, p.mesh.F);
  const ConstraintSet cs = ConstraintSet::Build(E.topology(), p.fixed);
  const Eigen::SparseMatrix<double> L = WeightedLaplacian(E.topology(), E.weights());
  std::vector<Eigen::Triplet<double>> t;
  for (int c = 0; c < L.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, c); it; ++it)
      if (cs.free_slot[it.row()] >= 0 && cs.free_slot[c] >= 0)
        t.emplace_back(cs.free_slot[it.row()], cs.free_slot[c], it.value());
  Eigen::SparseMatrix<double> A(cs.free.size(), cs.free.size());
  A.setFromTriplets(t.begin(), t.end());
  SparseCholesky chol(
      super ? CholeskyMethod::kSupernodal : CholeskyMethod::kSimplicial,
      state.range(2) ? CholeskyOrdering::kNestedDissection : CholeskyOrdering::kAmd);
  if (!chol.Factorize(A).ok()) state.SkipWithError("factorisation failed");
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(A.rows(), 3);
  Eigen::MatrixXd X;
  for (auto _ : state) benchmark::DoNotOptimize(chol.Solve(B, &X));
  state.SetLabel(p.name + (super ? " supernodal" : " simplicial") +
                 (state.range(2) ? " nested dissection" : " AMD"));
  state.counters["nnzL"] = static_cast<double>(chol.factor_nonzeros());
}

void BM_CholeskyFactorizeHessian(benchmark::State& state) {
  const DeformationProblem& p = Problem(static_cast<int>(state.range(0)));
  const ArapEnergy E(p.mesh.V, p.mesh.F);
  ConstraintSet cs = ConstraintSet::Build(E.topology(), p.fixed);
  BlockSparseAssembler a = E.MakeHessianAssembler(cs.free_slot, static_cast<int>(cs.free.size()));
  ArapHessianOptions o;
  o.psd = PsdMode::kClamp;
  E.AssembleHessian(p.initial, o, &a);
  SparseCholesky chol;
  (void)chol.Factorize(a.matrix());
  for (auto _ : state) benchmark::DoNotOptimize(chol.Factorize(a.matrix()));
  Label(state, p);
  state.counters["nnzL"] = static_cast<double>(chol.factor_nonzeros());
}

double Minimum(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

BENCHMARK(BM_LocalGlobalPrecompute)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LocalGlobalIteration)
    ->DenseRange(0, 4)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(10)
    ->Repetitions(10)
    ->ComputeStatistics("min", Minimum);
BENCHMARK(BM_HessianAssembly)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NewtonStep)->DenseRange(0, 4)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_CholeskyFactorizeHessian)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_AndersonDepth)
    ->ArgsProduct({{2, 3, 5, 8, 12, 20}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ComputeStatistics("min", Minimum);
BENCHMARK(BM_CholeskySolve3)
    ->ArgsProduct({{0}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(10)
    ->ComputeStatistics("min", Minimum);
BENCHMARK(BM_Solve)
    ->ArgsProduct({{0}, {0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Repetitions(5)
    ->ComputeStatistics("min", Minimum);
BENCHMARK(BM_Solve)
    ->ArgsProduct({{1, 2}, {0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
// The large spheres: Anderson by both rules (the 100k sphere to a gradient of 1e-8 takes 8 min
// on one thread) and Newton on the 25k sphere (minutes: run it alone,
// --benchmark_filter=BM_Solve/3/2/0).
BENCHMARK(BM_Solve)->ArgsProduct({{3}, {1, 2}, {0}})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Solve)->ArgsProduct({{3, 4}, {1}, {1}})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace glass

BENCHMARK_MAIN();
