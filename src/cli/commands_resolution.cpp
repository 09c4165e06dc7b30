// glass project / decimate / transfer: projection onto low ARAP energy, decimation keeping a
// vertex subset, and the high-res transfer back.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "io/dataset.h"
#include "io/mesh_io.h"
#include "resolution/decimate.h"
#include "resolution/transfer.h"
#include "solvers/geometry.h"
#include "solvers/projection.h"

namespace glass::cli {

namespace fs = std::filesystem;

CommandSpec ProjectSpec() {
  const ProjectionOptions o;
  CommandSpec spec;
  spec.name = "project";
  spec.summary =
      "the shape nearest to WSTAR whose relative ARAP energy w.r.t. W is <= tol (WSTAR may be a "
      "folder: then OUT is one, and W is one mesh or a folder paired by file name)";
  spec.Required("rest", "W", "rest mesh, or a folder of rest meshes paired by name");
  spec.Required("input", "WSTAR", "candidate mesh or folder of candidates");
  spec.Required("out", "OUT", "output mesh (a folder when --input is one)");
  spec.Option("solver", "local-global|newton|ceres", "projection solver", "local-global");
  spec.Option("tol", "T", "τ on the relative energy", FormatNumber(o.tolerance));
  spec.Option("reject", "R",
              "reject candidates whose relative energy is above R (real pose pairs are often "
              "above the default: their relative energy is printed)",
              FormatNumber(o.reject_threshold));
  AddWeightsFlag(&spec);
  return spec;
}

int RunProject(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, ProjectSpec());
  if (!a.ok()) return Fail(a.status());
  ProjectionOptions o;
  Result<ProjectionSolver> solver =
      FlagValue(ProjectionSolverFromName(a->Get("solver", "local-global")));
  if (!solver.ok()) return Fail(solver.status());
  o.solver = *solver;
  Result<double> tol = a->GetPositive("tol", o.tolerance),
                 reject = a->GetDouble("reject", o.reject_threshold);
  if (!tol.ok()) return Fail(tol.status());
  if (!reject.ok()) return Fail(reject.status());
  o.tolerance = *tol;
  o.reject_threshold = *reject;
  Result<WeightType> w = FlagValue(WeightTypeFromName(a->Get("weights", "cotan")));
  if (!w.ok()) return Fail(w.status());
  o.weights = *w;

  Result<Dataset> inputs = Inputs(a->Get("input"));
  if (!inputs.ok()) return Fail(inputs.status());
  const bool many = fs::is_directory(a->Get("input"));
  const bool rest_folder = fs::is_directory(a->Get("rest"));
  const int n = inputs->num_poses();
  // Every candidate's rest, paired by name in a rest folder (the file with the candidate's stem,
  // any mesh extension): a missing partner is an error before anything is projected or written.
  std::vector<std::string> rest_paths(n, a->Get("rest"));
  if (rest_folder)
    for (int k = 0; k < n; ++k) {
      const std::string& in = inputs->files[k];
      rest_paths[k].clear();
      for (const char* ext : {".obj", ".ply", ".off"}) {
        const fs::path p = fs::path(a->Get("rest")) / (Stem(in) + ext);
        if (fs::exists(p)) rest_paths[k] = p.string();
      }
      if (rest_paths[k].empty())
        return Fail(
            InvalidArgument(in + ": no rest mesh named " + Stem(in) + ".* in " + a->Get("rest")));
    }
  if (many) {
    Status st = MakeDir(a->Get("out"));
    if (!st.ok()) return Fail(st);
  }
  int projected = 0, feasible = 0, rejected = 0, failed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<ArapProjector> shared;  // one rest for all: precompute once
  for (int k = 0; k < n; ++k) {
    const std::string& in = inputs->files[k];
    const std::string& rest_path = rest_paths[k];
    std::unique_ptr<ArapProjector> own;
    ArapProjector* projector = shared.get();
    if (!projector) {
      Result<Mesh> rest = ReadMesh(rest_path);
      if (!rest.ok()) return Fail(rest.status());
      if (Status s = CheckRestMesh(rest->V, rest->F, rest_path); !s.ok()) return Fail(s);
      Status same = CheckSameTopology(inputs->mesh(k), in, rest->F, rest->V.rows(), rest_path);
      if (!same.ok()) return Fail(same);
      Result<ArapProjector> p = ArapProjector::Create(rest->V, rest->F, o);
      if (!p.ok()) return Fail(p.status());
      (rest_folder ? own : shared) = std::make_unique<ArapProjector>(std::move(p).value());
      projector = rest_folder ? own.get() : shared.get();
    }
    MatrixX3d X;
    const ProjectionReport r = projector->Project(inputs->poses[k], &X);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char line[512];
    std::snprintf(line, sizeof(line),
                  "[%d/%d] %s: %s, energy %.4g -> %.4g, distance to input %.4g (seed %.4g), "
                  "%d solves, %.3f s, ETA %.0f s",
                  k + 1, n, fs::path(in).filename().c_str(), ProjectionOutcomeName(r.outcome),
                  r.energy_before, r.energy_after, r.distance_to_candidate, r.distance_seed,
                  r.search_steps, r.seconds, elapsed / (k + 1) * (n - k - 1));
    std::cout << line << (r.status.ok() ? "" : "  [" + r.status.message() + "]") << std::endl;
    switch (r.outcome) {
      case ProjectionOutcome::kProjected:
        ++projected;
        break;
      case ProjectionOutcome::kAlreadyFeasible:
        ++feasible;
        break;
      case ProjectionOutcome::kRejected:
        ++rejected;
        continue;
      case ProjectionOutcome::kFailed:
        ++failed;
        continue;
    }
    const std::string out =
        many ? (fs::path(a->Get("out")) / (Stem(in) + ".obj")).string() : a->Get("out");
    Status st = WriteMesh(out, Mesh{X, inputs->F});
    if (!st.ok()) return Fail(st);
  }
  std::cout << "projected " << projected << ", already feasible " << feasible << ", rejected "
            << rejected << ", failed " << failed << "\n";
  if (rejected > 0)
    std::cerr << "glass project: " << rejected << " candidate(s) rejected: their relative energy "
              << "(printed above, 'energy X -> X') is above --reject "
              << FormatNumber(o.reject_threshold) << "; give a larger --reject to project them\n";
  if (failed > 0) return 1;
  return (!many && rejected > 0) ? 1 : 0;
}

CommandSpec DecimateSpec() {
  const DecimationOptions o;
  CommandSpec spec;
  spec.name = "decimate";
  spec.summary =
      "decimates the first pose keeping a vertex subset; writes every pose of DIR at low "
      "resolution (same names, .obj) and map.txt (low vertex -> original)";
  spec.Required("data", "DIR", "the poses (a folder, a list file or one mesh)");
  spec.Required("vertices", "N", "target vertex count");
  spec.Required("out", "DIR", "output folder");
  spec.Option("max-normal-deviation", "DEG", "largest face normal change of a collapse",
              FormatNumber(o.max_normal_deviation_deg));
  spec.Switch("triangulate", "accept polygon faces by fan-triangulating them");
  return spec;
}

int RunDecimate(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, DecimateSpec());
  if (!a.ok()) return Fail(a.status());
  DecimationOptions o;
  Result<int> nv = a->GetInt("vertices", o.target_vertices);
  if (!nv.ok()) return Fail(nv.status());
  o.target_vertices = *nv;
  Result<double> dev = a->GetDouble("max-normal-deviation", o.max_normal_deviation_deg);
  if (!dev.ok()) return Fail(dev.status());
  o.max_normal_deviation_deg = *dev;
  DatasetOptions dopt;
  dopt.triangulate = a->Has("triangulate");
  Result<Dataset> ds = LoadDataset(a->Get("data"), dopt);
  if (!ds.ok()) return Fail(ds.status());
  for (const auto& w : ds->warnings) std::cerr << "glass: warning: " << w << "\n";
  const auto t0 = std::chrono::steady_clock::now();
  Result<Decimation> d = DecimateKeepingVertices(ds->mesh(0), o);
  if (!d.ok()) return Fail(Status(d.status().code(), ds->files[0] + ": " + d.status().message()));
  std::cout << "decimated " << ds->files[0] << ": " << ds->num_vertices() << " -> "
            << d->low.V.rows() << " vertices, " << d->low.F.rows() << " faces in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s\n";
  const std::string out = a->Get("out");
  Status st = MakeDir(out);
  if (!st.ok()) return Fail(st);
  for (int k = 0; k < ds->num_poses(); ++k) {
    const std::string path = (fs::path(out) / (Stem(ds->files[k]) + ".obj")).string();
    st = WriteMesh(path, Mesh{RestrictToSubset(ds->poses[k], d->to_original), d->low.F});
    if (!st.ok()) return Fail(st);
  }
  st = WriteIndexMap((fs::path(out) / "map.txt").string(), d->to_original);
  if (!st.ok()) return Fail(st);
  std::cout << "wrote " << ds->num_poses() << " poses and map.txt to " << out << "\n";
  return 0;
}

CommandSpec TransferSpec() {
  const TransferOptions o;
  CommandSpec spec;
  spec.name = "transfer";
  spec.summary =
      "carries low-res shapes back to the high-res mesh (one factorisation for all shapes)";
  spec.Required("rest", "HIGHREST", "the high-resolution rest mesh");
  spec.Required("map", "MAP", "decimate's map.txt (low vertex -> original)");
  spec.Required("input", "LOWDIR_OR_FILE", "low-resolution shapes");
  spec.Required("out", "DIR", "output folder");
  spec.Option("tol", "T", "solver tolerance", FormatNumber(o.tolerance));
  spec.Option("max-iters", "N", "iterations at most", std::to_string(o.max_iterations));
  AddWeightsFlag(&spec);
  return spec;
}

int RunTransfer(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, TransferSpec());
  if (!a.ok()) return Fail(a.status());
  TransferOptions o;
  Result<double> tol = a->GetPositive("tol", o.tolerance);
  if (!tol.ok()) return Fail(tol.status());
  o.tolerance = *tol;
  Result<int> iters = a->GetInt("max-iters", o.max_iterations, 1);
  if (!iters.ok()) return Fail(iters.status());
  o.max_iterations = *iters;
  Result<WeightType> w = FlagValue(WeightTypeFromName(a->Get("weights", "cotan")));
  if (!w.ok()) return Fail(w.status());
  Result<Mesh> rest = ReadMesh(a->Get("rest"));
  if (!rest.ok()) return Fail(rest.status());
  Result<std::vector<int>> map = ReadIndexMap(a->Get("map"));
  if (!map.ok()) return Fail(map.status());
  for (int v : *map)
    if (v >= rest->V.rows())
      return Fail(InvalidArgument(a->Get("map") + ": vertex " + std::to_string(v) +
                                  " out of range for " + a->Get("rest") + " (" +
                                  std::to_string(rest->V.rows()) + " vertices)"));
  Result<Dataset> inputs = Inputs(a->Get("input"));
  if (!inputs.ok()) return Fail(inputs.status());
  if (inputs->num_vertices() != static_cast<int>(map->size()))
    return Fail(InvalidArgument(inputs->files[0] + ": " + std::to_string(inputs->num_vertices()) +
                                " vertices, but " + a->Get("map") + " maps " +
                                std::to_string(map->size())));
  const auto t0 = std::chrono::steady_clock::now();
  Result<HighResTransfer> tr = HighResTransfer::Create(*rest, *map, inputs->F, *w);
  if (!tr.ok()) return Fail(tr.status());
  std::cout << "factorised " << rest->V.rows() << "-vertex rest with " << map->size()
            << " constraints in "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
            << " s\n";
  Status st = MakeDir(a->Get("out"));
  if (!st.ok()) return Fail(st);
  const int n = inputs->num_poses();
  int unconverged = 0;
  for (int k = 0; k < n; ++k) {
    MatrixX3d high;
    const SolveReport r = tr->Transfer(inputs->poses[k], &high, o);
    if (!r.status.ok() && r.status.code() != StatusCode::kNoConvergence) return Fail(r.status);
    unconverged += !r.status.ok();
    const std::string out = (fs::path(a->Get("out")) / (Stem(inputs->files[k]) + ".obj")).string();
    st = WriteMesh(out, Mesh{high, rest->F});
    if (!st.ok()) return Fail(st);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    char line[256];
    std::snprintf(line, sizeof(line),
                  "[%d/%d] %s: %d iterations, relative energy %.4g, %.3f s, ETA %.0f s", k + 1, n,
                  fs::path(out).filename().c_str(), r.iterations, r.relative_energy, r.seconds,
                  elapsed / (k + 1) * (n - k - 1));
    std::cout << line << (r.status.ok() ? "" : "  [" + r.status.message() + "]") << std::endl;
  }
  return unconverged ? 1 : 0;
}

}  // namespace glass::cli
