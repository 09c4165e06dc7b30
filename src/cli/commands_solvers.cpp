// glass energy / deform / solvers / demo: the exact ARAP module from the command line.
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "cli/commands.h"
#include "common/limits.h"
#include "io/dataset.h"
#include "io/mesh_io.h"
#include "io/text_arrays.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "solvers/geometry.h"
#include "solvers/local_global.h"
#include "solvers/newton.h"
#include "solvers/solver_comparison.h"

namespace glass::cli {

namespace {

std::string Num(double v) { return FormatNumber(v); }

Result<WeightType> Weights(const Args& a) {
  return FlagValue(WeightTypeFromName(a.Get("weights", "cotan")));
}

// A constrained problem from handle files (glass deform, glass solvers): --mesh, --fixed,
// --moved, --to, --init.
struct HandleProblem {
  Mesh mesh;
  std::vector<int> constrained;  // --fixed then --moved
  MatrixX3d targets;             // #constrained×3
  MatrixX3d initial;             // #V×3: --init, else the rest pose
};

Result<HandleProblem> ReadHandleProblem(const Args& args) {
  const Args* a = &args;
  HandleProblem p;
  Result<Mesh> mesh = ReadMesh(a->Get("mesh"));
  if (!mesh.ok()) return mesh.status();
  if (Status s = CheckRestMesh(mesh->V, mesh->F, a->Get("mesh")); !s.ok()) return s;
  std::vector<int> fixed;
  if (a->Has("fixed")) {
    Result<std::vector<int>> f = ReadIndexFile(a->Get("fixed"));
    if (!f.ok()) return f.status();
    fixed = *f;
  }
  Result<std::vector<int>> moved = ReadIndexFile(a->Get("moved"));
  if (!moved.ok()) return moved.status();
  Result<MatrixX3d> to = ReadPositionFile(a->Get("to"));
  if (!to.ok()) return to.status();
  if (to->rows() != static_cast<Eigen::Index>(moved->size()))
    return InvalidArgument(a->Get("to") + ": " + std::to_string(to->rows()) + " positions for " +
                           std::to_string(moved->size()) + " moved vertices in " + a->Get("moved"));
  const int n = static_cast<int>(mesh->V.rows());
  std::vector<int> all = fixed;
  all.insert(all.end(), moved->begin(), moved->end());
  MatrixX3d targets(all.size(), 3);
  for (size_t k = 0; k < all.size(); ++k) {
    if (all[k] >= n)
      return InvalidArgument((k < fixed.size() ? a->Get("fixed") : a->Get("moved")) + ": vertex " +
                             std::to_string(all[k]) + " out of range (mesh has " +
                             std::to_string(n) + ")");
    targets.row(k) =
        k < fixed.size() ? MatrixX3d(mesh->V.row(all[k])) : MatrixX3d(to->row(k - fixed.size()));
  }
  MatrixX3d X = mesh->V;
  if (a->Has("init")) {
    Result<Mesh> init = ReadMesh(a->Get("init"));
    if (!init.ok()) return init.status();
    if (init->V.rows() != n)
      return InvalidArgument(a->Get("init") + ": vertex count differs from the mesh");
    X = init->V;
  }
  p.mesh = std::move(*mesh);
  p.constrained = std::move(all);
  p.targets = std::move(targets);
  p.initial = std::move(X);
  return p;
}

}  // namespace

namespace {

// --fixed --moved --to --init: a handle problem (ReadHandleProblem).
void AddHandleFlags(CommandSpec* spec, bool required) {
  if (required) {
    spec->Required("mesh", "M", "rest mesh");
  } else {
    spec->Option("mesh", "M", "rest mesh (a handle problem)");
  }
  spec->Option("fixed", "IDX", "vertices that stay where M has them (index file)");
  if (required) {
    spec->Required("moved", "IDX", "vertices moved to --to (index file)");
    spec->Required("to", "POS", "one 'x y z' line per index of --moved");
  } else {
    spec->Option("moved", "IDX", "vertices moved to --to (index file)");
    spec->Option("to", "POS", "one 'x y z' line per index of --moved");
  }
  spec->Option("init", "MESH", "starting positions", "M with the handles moved");
}

const char* kIndexNotes =
    "IDX: text file of vertex indices (0-based, whitespace separated, # comments)\n"
    "POS: text file with one \"x y z\" line per index of --moved, in the same order";

}  // namespace

CommandSpec EnergySpec() {
  CommandSpec spec;
  spec.name = "energy";
  spec.summary =
      "prints \"energy <E> relative <E_rel>\" of DEFORMED w.r.t. REST; --convention paper: the "
      "GLASS authors' mean mean-value energy beside E_rel";
  spec.positional = "REST DEFORMED";
  AddWeightsFlag(&spec);
  spec.Option("convention", "glass|paper", "energy convention", "glass");
  return spec;
}

int RunEnergy(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, EnergySpec());
  if (!a.ok()) return Fail(a.status());
  if (a->positional().size() != 2)
    return Fail(a->Usage("expected two meshes, REST and DEFORMED (got " +
                         std::to_string(a->positional().size()) + ")"));
  Result<WeightType> w = Weights(*a);
  if (!w.ok()) return Fail(w.status());
  const std::string convention = a->Get("convention", "glass");
  if (convention != "glass" && convention != "paper")
    return Fail(a->Usage("--convention " + convention + ": expected glass or paper"));
  if (convention == "paper" && a->Has("weights"))
    return Fail(UsageError("--convention paper fixes the weights (mean-value); drop --weights"));
  const std::string& rest_path = a->positional()[0];
  const std::string& def_path = a->positional()[1];
  Result<Mesh> rest = ReadMesh(rest_path);
  if (!rest.ok()) return Fail(rest.status());
  if (Status s = CheckRestMesh(rest->V, rest->F, rest_path); !s.ok()) return Fail(s);
  Result<Mesh> def = ReadMesh(def_path);
  if (!def.ok()) return Fail(def.status());
  if (Status same = CheckSameTopology(*def, def_path, rest->F, rest->V.rows(), rest_path);
      !same.ok())
    return Fail(same);
  const ArapEnergy energy(rest->V, rest->F, *w);
  const double e = energy.Value(def->V);
  if (!std::isfinite(e))
    return Fail(Status(StatusCode::kNumericalError,
                       def_path + ": the energy is not finite (NaN or Inf coordinates?)"));
  if (convention == "paper") {
    // The authors' units beside glass's: the ratio converts their thresholds for this pair.
    const double paper = PaperArapEnergy(rest->V, rest->F, def->V);
    const double relative = e / energy.rest_norm();
    std::cout << "paper " << Num(paper) << " relative " << Num(relative) << " ratio "
              << Num(relative / paper) << " uniform-strain ratio "
              << Num(1.0 / PaperEnergyScale(rest->V, rest->F)) << "\n";
    return 0;
  }
  std::cout << "energy " << Num(e) << " relative " << Num(e / energy.rest_norm()) << "\n";
  return 0;
}

CommandSpec DeformSpec() {
  CommandSpec spec;
  spec.name = "deform";
  spec.summary =
      "constrained ARAP deformation: --fixed stay, --moved go to --to; writes the result and "
      "prints energy, exact gradient norm and relative gradient";
  AddHandleFlags(&spec, /*required=*/true);
  spec.Required("out", "OUT", "result mesh (format from the extension)");
  spec.Option("solver", "newton|local-global", "solver", "newton");
  spec.Option("stop", "gradient|change",
              "gradient: exact gradient below tol·max(|∇E₀|, G); change: relative energy change",
              "gradient");
  spec.Option("tol", "T", "stop tolerance", "1e-8 for newton, 1e-6 for local-global");
  spec.Option("max-iters", "N", "iterations at most (0 = the solver's default)", "0");
  AddWeightsFlag(&spec);
  spec.notes = kIndexNotes;
  return spec;
}

int RunDeform(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, DeformSpec());
  if (!a.ok()) return Fail(a.status());
  Result<WeightType> w = Weights(*a);
  if (!w.ok()) return Fail(w.status());
  const std::string solver_name = a->Get("solver", "newton");
  if (solver_name != "newton" && solver_name != "local-global")
    return Fail(
        UsageError("unknown --solver '" + solver_name + "' (expected local-global or newton)"));
  StopRule stop = StopRule::kGradient;
  std::string valid;
  if (!FindEnum(a->Get("stop", "gradient"), StopRuleNames(), &stop, &valid))
    return Fail(UsageError("--stop " + a->Get("stop") + ": expected one of " + valid));
  // Each solver's own default tolerance (Newton's gradient stop is tighter: it costs a step).
  const double default_tol = solver_name == "newton" && stop == StopRule::kGradient
                                 ? NewtonOptions{}.tolerance
                                 : LocalGlobalOptions{}.tolerance;
  Result<double> tol = a->GetPositive("tol", default_tol);
  if (!tol.ok()) return Fail(tol.status());
  Result<int> iters = a->GetInt("max-iters", 0, 0);
  if (!iters.ok()) return Fail(iters.status());

  Result<HandleProblem> problem = ReadHandleProblem(*a);
  if (!problem.ok()) return Fail(problem.status());
  const Mesh* mesh = &problem->mesh;
  const std::vector<int>& all = problem->constrained;
  const MatrixX3d& targets = problem->targets;
  MatrixX3d X = problem->initial;
  SolveReport rep;
  if (solver_name == "newton") {
    Result<NewtonSolver> s = NewtonSolver::Create(mesh->V, mesh->F, all, *w);
    if (!s.ok()) return Fail(s.status());
    NewtonOptions o;
    o.stop = stop;
    o.tolerance = *tol;
    if (*iters > 0) o.max_iterations = *iters;
    rep = s->Solve(targets, &X, o);
  } else {
    Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(mesh->V, mesh->F, all, *w);
    if (!s.ok()) return Fail(s.status());
    LocalGlobalOptions o;
    o.stop = stop;
    o.tolerance = *tol;
    o.anderson_depth = 8;  // the fastest depth (bench_solvers AndersonDepth)
    if (*iters > 0) o.max_iterations = *iters;
    rep = s->Solve(targets, &X, o);
  }
  std::cout << solver_name << ": iterations " << rep.iterations << " energy " << Num(rep.energy)
            << " relative " << Num(rep.relative_energy) << " gradient " << Num(rep.gradient_norm)
            << " relative gradient " << Num(rep.relative_gradient()) << " time " << rep.seconds
            << " s\n";
  if (!rep.status.ok() && rep.status.code() != StatusCode::kNoConvergence) return Fail(rep.status);
  if (!rep.status.ok()) std::cerr << "glass: warning: " << rep.status.message() << "\n";
  Status st = WriteMesh(a->Get("out"), Mesh{X, mesh->F});
  if (!st.ok()) return Fail(st);
  std::cout << "wrote " << a->Get("out") << "\n";
  return rep.status.ok() ? 0 : 1;
}

namespace {

std::string StatusWord(const Status& st) {
  if (st.ok()) return "ok";
  return st.code() == StatusCode::kNoConvergence ? "cap" : "failed";
}

// A number cell; "-" where the row has no such value (NaN: a projection without a result).
std::string Cell(double v) { return std::isnan(v) ? "-" : FormatShort(v); }

// Progress on stderr as each solver finishes (a comparison on a large mesh runs for minutes).
void PrintSolverProgress(const SolverRow& r, int done, int total) {
  std::fprintf(stderr, "solvers: %d of %d, %s: %s in %.1f s\n", done, total, r.name.c_str(),
               StatusWord(r.report.status).c_str(), r.report.seconds);
}

// One row per solver: the columns of the README's Solvers section, then why each row that is
// not ok stopped.
// projection: the pair form's rows (distance to the candidate and μ beside the energy).
void PrintSolverRows(const std::vector<SolverRow>& rows, bool projection = false) {
  if (projection) std::printf("%-22s %-9s ", "distance", "mu");
  // A pair's PD is the proximal Hessian's, 2I + μ∇²E; its eigenvalue column stays ∇²E's (negative
  // ones are a minimum while 2 + μλ > 0), so the header says which.
  std::printf("%-30s %-6s %-22s %-9s %-9s %-9s %-3s %-28s %-12s %-9s %s\n", "solver", "status",
              "energy", "gap", "gradient", "rel.grad", "PD",
              projection ? "eigenvalues of hess(E)" : "smallest eigenvalues", "iterations", "ms",
              "threads");
  for (const SolverRow& r : rows) {
    std::string eig = r.hessian_ok ? "" : "-";
    for (double v : r.hessian.smallest) eig += (eig.empty() ? "" : " ") + FormatShort(v);
    std::string its = std::to_string(r.report.iterations);
    if (r.report.inner_iterations) its += "+" + std::to_string(r.report.inner_iterations);
    if (projection)
      std::printf("%-22s %-9s ", r.has_result ? Num(r.distance).c_str() : "-", Cell(r.mu).c_str());
    std::printf("%-30s %-6s %-22s %-9s %-9s %-9s %-3s %-28s %-12s %-9.1f %d\n", r.name.c_str(),
                StatusWord(r.report.status).c_str(), Num(r.report.energy).c_str(),
                Cell(r.gap).c_str(), Cell(r.report.gradient_norm).c_str(),
                Cell(r.report.relative_gradient()).c_str(),
                r.hessian_ok ? (r.hessian.positive_definite ? "yes" : "no") : "-", eig.c_str(),
                its.c_str(), r.report.seconds * 1e3, r.threads);
  }
  for (const SolverRow& r : rows)
    if (!r.report.status.ok())
      std::printf("%s: %s: %s\n", r.name.c_str(), StatusWord(r.report.status).c_str(),
                  r.report.status.message().c_str());
}

// Numbers as JSON: NaN (no such value) as null.
nlohmann::json JsonNumber(double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); }

// projection: the pair form's rows, with distance, μ and has_result.
nlohmann::json SolverRowsJson(const std::vector<SolverRow>& rows, int vertices, bool projection) {
  nlohmann::json out;
  out["vertices"] = vertices;
  out["solvers"] = nlohmann::json::array();
  for (const SolverRow& r : rows) {
    nlohmann::json j;
    j["solver"] = r.name;
    j["status"] = StatusWord(r.report.status);
    j["message"] = r.report.status.message();
    j["energy"] = r.report.energy;
    j["relative_energy"] = r.report.relative_energy;
    j["gap"] = JsonNumber(r.gap);
    j["gradient_norm"] = JsonNumber(r.report.gradient_norm);
    j["initial_gradient_norm"] = r.report.initial_gradient_norm;
    j["gradient_scale"] = r.report.gradient_scale;
    j["relative_gradient"] = JsonNumber(r.report.relative_gradient());
    if (r.hessian_ok) {
      j["positive_definite"] = r.hessian.positive_definite;
      j["smallest_eigenvalues"] = r.hessian.smallest;
    } else {
      j["positive_definite"] = nullptr;
      j["hessian_message"] = r.hessian_message;
    }
    j["iterations"] = r.report.iterations;
    j["inner_iterations"] = r.report.inner_iterations;
    j["seconds"] = r.report.seconds;
    j["threads"] = r.threads;
    if (projection) {
      j["has_result"] = r.has_result;  // false: no feasible shape (X is the candidate)
      j["distance"] = JsonNumber(r.distance);
      j["mu"] = JsonNumber(r.mu);
      // smallest_eigenvalues are ∇²E's; positive_definite is about 2I + μ∇²E, whose smallest
      // eigenvalue this is.
      if (r.hessian_ok) j["proximal_smallest_eigenvalue"] = r.proximal_smallest_eigenvalue;
    }
    out["solvers"].push_back(j);
  }
  return out;
}

}  // namespace

CommandSpec SolversSpec() {
  CommandSpec spec;
  spec.name = "solvers";
  spec.summary =
      "every solver on a deformation (as deform) or every projection solver on a pair (as "
      "project), certified with the exact derivatives: energy, gap to the best, exact gradient, "
      "Hessian eigenvalues, iterations, time, threads";
  spec.usages = {
      "--mesh M [--fixed IDX] --moved IDX --to POS [--init MESH] [--tol 1e-8] "
      "[--max-iters N] [--no-ceres] [options]",
      "--rest W --candidate WSTAR [--tol 1e-5] [--reject 1e-3] [options]"};
  AddHandleFlags(&spec, /*required=*/false);
  spec.Option("rest", "W", "rest mesh of a pair (projection solvers)");
  spec.Option("candidate", "WSTAR", "candidate of a pair");
  spec.Option("tol", "T", "relative gradient (handles) or τ (a pair)", "1e-8 / 1e-5");
  spec.Option("reject", "R", "a pair: reject threshold", "1e-3");
  spec.Option("max-iters", "N", "iterations at most (handles)");
  spec.Option("threads", "T", "threads of every solver (0 = all cores)", "1");
  spec.Switch("no-ceres", "skip the six Ceres rows");
  spec.Switch("no-hessian", "skip the Hessian certificate");
  spec.Switch("json", "print JSON instead of the table");
  spec.notes = kIndexNotes;
  return spec;
}

int RunSolvers(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, SolversSpec());
  if (!a.ok()) return Fail(a.status());
  const bool pair = a->Has("rest") || a->Has("candidate");
  if (pair && a->Has("mesh"))
    return Fail(a->Usage("--mesh (handles) or --rest/--candidate (a pair), not both"));
  for (const char* req : pair ? std::vector<const char*>{"rest", "candidate"}
                              : std::vector<const char*>{"mesh", "moved", "to"})
    if (!a->Has(req)) return Fail(a->Usage(std::string("missing --") + req));
  Result<int> threads = a->GetInt("threads", 1, 0);
  if (!threads.ok()) return Fail(threads.status());
  if (Status s = CheckThreadCount("--threads", *threads); !s.ok())
    return Fail(UsageError(s.message()));
  // The process's thread count is the command's to set (library code leaves it alone).
  const int t = *threads > 0 ? *threads : omp_get_num_procs();
  omp_set_num_threads(t);
  const bool hessian = !a->Has("no-hessian");
  Result<std::vector<SolverRow>> rows = std::vector<SolverRow>{};
  int vertices = 0;
  if (pair) {
    ProjectionOptions po;
    Result<double> tol = a->GetPositive("tol", po.tolerance);
    if (!tol.ok()) return Fail(tol.status());
    Result<double> reject = a->GetPositive("reject", po.reject_threshold);
    if (!reject.ok()) return Fail(reject.status());
    po.tolerance = *tol;
    po.reject_threshold = *reject;
    Result<Mesh> rest = ReadMesh(a->Get("rest"));
    if (!rest.ok()) return Fail(rest.status());
    if (Status s = CheckRestMesh(rest->V, rest->F, a->Get("rest")); !s.ok()) return Fail(s);
    Result<Mesh> cand = ReadMesh(a->Get("candidate"));
    if (!cand.ok()) return Fail(cand.status());
    Status same =
        CheckSameTopology(*cand, a->Get("candidate"), rest->F, rest->V.rows(), a->Get("rest"));
    if (!same.ok()) return Fail(same);
    vertices = static_cast<int>(rest->V.rows());
    rows = CompareProjectionSolvers(rest->V, rest->F, cand->V, po, hessian, PrintSolverProgress);
  } else {
    SolverComparisonOptions o;
    Result<double> tol = a->GetPositive("tol", o.tolerance);
    if (!tol.ok()) return Fail(tol.status());
    Result<int> iters = a->GetInt("max-iters", o.max_iterations, 1);
    if (!iters.ok()) return Fail(iters.status());
    o.tolerance = *tol;
    o.max_iterations = *iters;
    o.ceres = a->Has("no-ceres") ? SolverComparisonOptions::Ceres::kNone
                                 : SolverComparisonOptions::Ceres::kAll;
    o.hessian_check = hessian;
    o.ceres_threads = t;
    o.on_row = PrintSolverProgress;
    Result<HandleProblem> p = ReadHandleProblem(*a);
    if (!p.ok()) return Fail(p.status());
    vertices = static_cast<int>(p->mesh.V.rows());
    rows = CompareSolvers(p->mesh.V, p->mesh.F, p->constrained, p->targets, p->initial, o);
  }
  if (!rows.ok()) return Fail(rows.status());
  if (a->Has("json"))
    std::cout << SolverRowsJson(*rows, vertices, pair).dump(2) << "\n";
  else
    PrintSolverRows(*rows, pair);
  return 0;
}

CommandSpec DemoSpec() {
  CommandSpec spec;
  spec.name = "demo";
  spec.summary =
      "the bent tube with every solver (the glass solvers table, Ceres in its default "
      "configuration); writes tube-rest.obj, tube-newton.obj, tube-local-global.obj";
  spec.Option("out", "DIR", "output folder", "out/demo");
  return spec;
}

int RunDemo(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, DemoSpec());
  if (!a.ok()) return Fail(a.status());
  const std::string out = a->Get("out", "out/demo");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return Fail(IoError(out + ": cannot create folder (" + ec.message() + ")"));
  const DeformationProblem p = BentTubeProblem();
  std::cout << "bent tube: " << p.mesh.V.rows() << " vertices, " << p.fixed.size()
            << " fixed; ring 109 rotated 60° about +y through (0,0,5); every solver to a relative"
               " gradient of 1e-8 ("
            << omp_get_max_threads() << (omp_get_max_threads() == 1 ? " thread)\n" : " threads)\n");
  SolverComparisonOptions o;
  o.ceres = SolverComparisonOptions::Ceres::kDefault;  // glass solvers runs all six
  Result<std::vector<SolverRow>> rows =
      CompareSolvers(p.mesh.V, p.mesh.F, p.fixed, p.targets, p.initial, o);
  if (!rows.ok()) return Fail(rows.status());
  PrintSolverRows(*rows);
  const MatrixX3d* newton = nullptr;
  const MatrixX3d* plain = nullptr;
  bool all_ok = true;
  for (const SolverRow& r : *rows) {
    if (r.name == "newton") newton = &r.X;
    if (r.name == "local-global") plain = &r.X;
    all_ok = all_ok && r.report.status.ok();
  }
  for (const auto& [name, X] :
       {std::pair<std::string, const MatrixX3d*>{"tube-rest.obj", &p.mesh.V},
        {"tube-newton.obj", newton},
        {"tube-local-global.obj", plain}}) {
    Status st = WriteMesh(out + "/" + name, Mesh{*X, p.mesh.F});
    if (!st.ok()) return Fail(st);
  }
  std::cout << "wrote " << out << "/tube-rest.obj, tube-newton.obj, tube-local-global.obj\n";
  return all_ok ? 0 : 1;
}

}  // namespace glass::cli
