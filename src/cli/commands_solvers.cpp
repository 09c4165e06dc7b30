// glass energy / deform / demo: the exact ARAP module from the command line.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "io/mesh_io.h"
#include "io/text_arrays.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "solvers/geometry.h"
#include "solvers/local_global.h"
#include "solvers/newton.h"

namespace glass::cli {

namespace {

std::string Num(double v) { return FormatNumber(v); }

Result<WeightType> Weights(const Args& a) {
  return FlagValue(WeightTypeFromName(a.Get("weights", "cotan")));
}

}  // namespace

int RunEnergy(const std::vector<std::string>& argv) {
  const char* usage =
      "usage: glass energy REST DEFORMED [--weights cotan|cotan-raw|uniform|mean-value] "
      "[--convention glass|paper]";
  Result<Args> a = Args::Parse(argv, {"weights", "convention"}, {}, /*positional=*/true);
  if (!a.ok()) return Fail(a.status());
  if (a->positional().size() != 2) return Fail(UsageError(usage));
  Result<WeightType> w = Weights(*a);
  if (!w.ok()) return Fail(w.status());
  const std::string convention = a->Get("convention", "glass");
  if (convention != "glass" && convention != "paper")
    return Fail(UsageError("--convention " + convention + ": expected glass or paper\n" + usage));
  if (convention == "paper" && a->Has("weights"))
    return Fail(UsageError("--convention paper fixes the weights (mean-value); drop --weights"));
  const std::string& rest_path = a->positional()[0];
  const std::string& def_path = a->positional()[1];
  Result<Mesh> rest = ReadMesh(rest_path);
  if (!rest.ok()) return Fail(rest.status());
  if (Status s = CheckRestMesh(rest->V, rest->F, rest_path); !s.ok()) return Fail(s);
  Result<Mesh> def = ReadMesh(def_path);
  if (!def.ok()) return Fail(def.status());
  if (def->V.rows() != rest->V.rows())
    return Fail(
        InvalidArgument(def_path + ": vertex count differs: " + std::to_string(def->V.rows()) +
                        " vertices, but " + rest_path + " has " + std::to_string(rest->V.rows())));
  if (def->F != rest->F)
    return Fail(InvalidArgument(def_path + ": face list differs from " + rest_path));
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

int RunDeform(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(
      argv,
      {"mesh", "fixed", "moved", "to", "out", "solver", "tol", "max-iters", "weights", "init"}, {});
  if (!a.ok()) return Fail(a.status());
  for (const char* req : {"mesh", "moved", "to", "out"})
    if (!a->Has(req))
      return Fail(UsageError(
          std::string("glass deform: missing --") + req +
          "\nusage: glass deform --mesh M [--fixed IDX] --moved IDX --to POS --out OUT"
          " [--solver local-global|newton] [--tol T] [--max-iters N] [--weights W] [--init MESH]"));
  Result<WeightType> w = Weights(*a);
  if (!w.ok()) return Fail(w.status());
  Result<double> tol = a->GetPositive("tol", 1e-6);
  if (!tol.ok()) return Fail(tol.status());
  Result<int> iters = a->GetInt("max-iters", 0, 0);
  if (!iters.ok()) return Fail(iters.status());
  const std::string solver_name = a->Get("solver", "newton");
  if (solver_name != "newton" && solver_name != "local-global")
    return Fail(
        UsageError("unknown --solver '" + solver_name + "' (expected local-global or newton)"));

  Result<Mesh> mesh = ReadMesh(a->Get("mesh"));
  if (!mesh.ok()) return Fail(mesh.status());
  if (Status s = CheckRestMesh(mesh->V, mesh->F, a->Get("mesh")); !s.ok()) return Fail(s);
  std::vector<int> fixed;
  if (a->Has("fixed")) {
    Result<std::vector<int>> f = ReadIndexFile(a->Get("fixed"));
    if (!f.ok()) return Fail(f.status());
    fixed = *f;
  }
  Result<std::vector<int>> moved = ReadIndexFile(a->Get("moved"));
  if (!moved.ok()) return Fail(moved.status());
  Result<MatrixX3d> to = ReadPositionFile(a->Get("to"));
  if (!to.ok()) return Fail(to.status());
  if (to->rows() != static_cast<Eigen::Index>(moved->size()))
    return Fail(InvalidArgument(a->Get("to") + ": " + std::to_string(to->rows()) +
                                " positions for " + std::to_string(moved->size()) +
                                " moved vertices in " + a->Get("moved")));
  const int n = static_cast<int>(mesh->V.rows());
  std::vector<int> all = fixed;
  all.insert(all.end(), moved->begin(), moved->end());
  MatrixX3d targets(all.size(), 3);
  for (size_t k = 0; k < all.size(); ++k) {
    if (all[k] >= n)
      return Fail(InvalidArgument((k < fixed.size() ? a->Get("fixed") : a->Get("moved")) +
                                  ": vertex " + std::to_string(all[k]) +
                                  " out of range (mesh has " + std::to_string(n) + ")"));
    targets.row(k) =
        k < fixed.size() ? MatrixX3d(mesh->V.row(all[k])) : MatrixX3d(to->row(k - fixed.size()));
  }
  MatrixX3d X = mesh->V;
  if (a->Has("init")) {
    Result<Mesh> init = ReadMesh(a->Get("init"));
    if (!init.ok()) return Fail(init.status());
    if (init->V.rows() != n)
      return Fail(InvalidArgument(a->Get("init") + ": vertex count differs from the mesh"));
    X = init->V;
  }
  SolveReport rep;
  if (solver_name == "newton") {
    Result<NewtonSolver> s = NewtonSolver::Create(mesh->V, mesh->F, all, *w);
    if (!s.ok()) return Fail(s.status());
    NewtonOptions o;
    o.tolerance = *tol;
    if (*iters > 0) o.max_iterations = *iters;
    rep = s->Solve(targets, &X, o);
  } else {
    Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(mesh->V, mesh->F, all, *w);
    if (!s.ok()) return Fail(s.status());
    LocalGlobalOptions o;
    o.tolerance = *tol;
    o.anderson_depth = 5;
    if (*iters > 0) o.max_iterations = *iters;
    rep = s->Solve(targets, &X, o);
  }
  std::cout << solver_name << ": iterations " << rep.iterations << " energy " << Num(rep.energy)
            << " relative " << Num(rep.relative_energy) << " time " << rep.seconds << " s\n";
  if (!rep.status.ok() && rep.status.code() != StatusCode::kNoConvergence) return Fail(rep.status);
  if (!rep.status.ok()) std::cerr << "glass: warning: " << rep.status.message() << "\n";
  Status st = WriteMesh(a->Get("out"), Mesh{X, mesh->F});
  if (!st.ok()) return Fail(st);
  std::cout << "wrote " << a->Get("out") << "\n";
  return rep.status.ok() ? 0 : 1;
}

int RunDemo(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, {"out"}, {});
  if (!a.ok()) return Fail(a.status());
  const std::string out = a->Get("out", "out/demo");
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) return Fail(IoError(out + ": cannot create folder (" + ec.message() + ")"));
  const DeformationProblem p = BentTubeProblem();
  std::cout << "bent tube: " << p.mesh.V.rows() << " vertices, " << p.fixed.size()
            << " fixed; ring 109 rotated 60° about +y through (0,0,5)\n";
  Result<LocalGlobalSolver> lg = LocalGlobalSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  if (!lg.ok()) return Fail(lg.status());
  Result<NewtonSolver> nt = NewtonSolver::Create(p.mesh.V, p.mesh.F, p.fixed);
  if (!nt.ok()) return Fail(nt.status());
  MatrixX3d X_lg = p.initial, X_aa = p.initial, X_nt = p.initial;
  LocalGlobalOptions plain;
  const SolveReport r1 = lg->Solve(p.targets, &X_lg, plain);
  LocalGlobalOptions accel;
  accel.anderson_depth = 5;
  const SolveReport r2 = lg->Solve(p.targets, &X_aa, accel);
  const SolveReport r3 = nt->Solve(p.targets, &X_nt, NewtonOptions{});
  auto line = [](const char* name, const SolveReport& r) {
    std::cout << "  " << name << ": " << r.iterations << " iterations, " << r.seconds * 1e3 << " ms"
              << (r.inner_iterations ? " (+" + std::to_string(r.inner_iterations) + " local-global)"
                                     : std::string())
              << ", energy " << Num(r.energy) << " (relative " << Num(r.relative_energy) << ")"
              << (r.status.ok() ? "" : "  [" + r.status.message() + "]") << "\n";
  };
  line("local-global           ", r1);
  line("local-global + Anderson", r2);
  line("Newton (exact Hessian) ", r3);
  for (const auto& [name, X] :
       {std::pair<std::string, const MatrixX3d*>{"tube-rest.obj", &p.mesh.V},
        {"tube-newton.obj", &X_nt},
        {"tube-local-global.obj", &X_lg}}) {
    Status st = WriteMesh(out + "/" + name, Mesh{*X, p.mesh.F});
    if (!st.ok()) return Fail(st);
  }
  std::cout << "wrote " << out << "/tube-rest.obj, tube-newton.obj, tube-local-global.obj\n";
  return (r1.status.ok() && r2.status.ok() && r3.status.ok()) ? 0 : 1;
}

}  // namespace glass::cli
