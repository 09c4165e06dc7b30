// The glass Python module (pybind11): meshes and datasets as numpy arrays, the exact ARAP energy
// (value, gradient, Hessian as scipy.sparse), the solvers and the projection, decimation and
// transfer, and the VAE. Arrays cross as numpy float64 (#V×3 positions) and int32 (#F×3 faces);
// results are moved into numpy without a copy, inputs are copied once into glass's column-major
// matrices (numpy's row-major layout cannot alias them). A failed Status raises ValueError
// (bad input), OSError (I/O) or RuntimeError (numerical failure), with glass's message.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "io/dataset.h"
#include "io/mesh_io.h"
#include "io/npz.h"
#include "resolution/decimate.h"
#include "resolution/transfer.h"
#include "solvers/arap_energy.h"
#include "solvers/ceres_arap.h"
#include "solvers/geometry.h"
#include "solvers/local_global.h"
#include "solvers/newton.h"
#include "solvers/projection.h"
#include "vae/shape_vae.h"

namespace py = pybind11;

namespace glass {
namespace {

[[noreturn]] void Raise(const Status& s) {
  switch (s.code()) {
    case StatusCode::kIoError:
      PyErr_SetString(PyExc_OSError, s.message().c_str());
      throw py::error_already_set();
    case StatusCode::kInvalidArgument:
    case StatusCode::kParseError:
    case StatusCode::kUsage:
      throw py::value_error(s.message());
    default:
      throw std::runtime_error(s.message());
  }
}

void Check(const Status& s) {
  if (!s.ok()) Raise(s);
}

template <typename T>
T Take(Result<T> r) {
  if (!r.ok()) Raise(r.status());
  return std::move(r).value();
}

WeightType Weights(const std::string& name) { return Take(WeightTypeFromName(name)); }

// The C++ API takes these as preconditions; from Python they are input, checked here (a bad
// index would read past V).
// V #V×3, F #F×3 as an ARAP rest mesh (faces, indices in range, finite, no degenerate triangle).
void CheckRest(const MatrixX3d& V, const MatrixX3i& F) { Check(CheckRestMesh(V, F, "rest mesh")); }
// X #V×3 with the rest mesh's vertex count.
void CheckPose(const MatrixX3d& X, Eigen::Index num_vertices, const char* what) {
  if (X.rows() != num_vertices)
    throw py::value_error(std::string(what) + " has " + std::to_string(X.rows()) +
                          " rows, the mesh " + std::to_string(num_vertices) + " vertices");
}

// N×V×3 numpy array ↔ poses.
py::array_t<double> Stack(const std::vector<MatrixX3d>& poses) {
  const py::ssize_t n = static_cast<py::ssize_t>(poses.size()),
                    v = poses.empty() ? 0 : poses[0].rows();
  py::array_t<double> out({n, v, py::ssize_t{3}});
  auto a = out.mutable_unchecked<3>();
  for (py::ssize_t k = 0; k < n; ++k)
    for (py::ssize_t i = 0; i < v; ++i)
      for (py::ssize_t c = 0; c < 3; ++c) a(k, i, c) = poses[k](i, c);
  return out;
}

std::vector<MatrixX3d> Unstack(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& x) {
  if (x.ndim() != 3 || x.shape(2) != 3)
    throw py::value_error("expected an N×V×3 array of positions");
  auto a = x.unchecked<3>();
  std::vector<MatrixX3d> poses(x.shape(0), MatrixX3d(x.shape(1), 3));
  for (py::ssize_t k = 0; k < x.shape(0); ++k)
    for (py::ssize_t i = 0; i < x.shape(1); ++i)
      for (py::ssize_t c = 0; c < 3; ++c) poses[k](i, c) = a(k, i, c);
  return poses;
}

py::dict Report(const SolveReport& r) {
  py::dict d;
  d["ok"] = r.status.ok();
  d["message"] = r.status.message();
  d["iterations"] = r.iterations;
  d["inner_iterations"] = r.inner_iterations;
  d["energy"] = r.energy;
  d["relative_energy"] = r.relative_energy;
  d["gradient_norm"] = r.gradient_norm;
  d["relative_gradient"] = r.relative_gradient();
  d["seconds"] = r.seconds;
  return d;
}

// (X, report) of a constrained solve: X0 #V×3 start, targets #fixed×3.
template <typename Solver, typename Options>
py::tuple Solve(Solver& solver, const MatrixX3d& targets, MatrixX3d X0, const Options& o) {
  SolveReport r;
  {
    py::gil_scoped_release release;
    r = solver.Solve(targets, &X0, o);
  }
  return py::make_tuple(std::move(X0), Report(r));
}

}  // namespace
}  // namespace glass

PYBIND11_MODULE(glass, m) {
  using namespace glass;
  m.doc() =
      "glass: GLASS shape augmentation on exact ARAP solvers (Muralikrishnan et al., CVPR 2022). "
      "Positions are float64 arrays #V×3, faces int32 #F×3, pose sets N×V×3.";

  m.def(
      "read_mesh",
      [](const std::string& path) {
        Mesh mesh = Take(ReadMesh(path));
        return py::make_tuple(std::move(mesh.V), std::move(mesh.F));
      },
      py::arg("path"), "(V #V×3, F #F×3) of an OBJ, PLY or OFF file");
  m.def(
      "write_mesh",
      [](const std::string& path, const MatrixX3d& V, const MatrixX3i& F) {
        Check(ValidateMesh(Mesh{V, F}, path));
        Check(WriteMesh(path, Mesh{V, F}));
      },
      py::arg("path"), py::arg("V"), py::arg("F"), "writes V, F (format from the extension)");
  m.def(
      "load_dataset",
      [](const std::string& path) {
        Dataset d = Take(LoadDataset(path));
        return py::make_tuple(Stack(d.poses), std::move(d.F), d.files);
      },
      py::arg("path"),
      "(poses N×V×3, F, files) of a folder, list file or mesh sharing one triangulation");
  m.def(
      "write_npz",
      [](const std::string& path, const py::array_t<double>& poses, const MatrixX3i& F,
         std::vector<int64_t> ids) {
        ShapeArrays arrays = NumberedShapes(Unstack(poses), F);
        for (const MatrixX3d& P : arrays.shapes) Check(ValidateMesh(Mesh{P, F}, path));
        if (!ids.empty()) arrays.ids = std::move(ids);
        Check(WriteShapesNpz(path, arrays));
      },
      py::arg("path"), py::arg("poses"), py::arg("F"), py::arg("ids") = std::vector<int64_t>{},
      "shapes.npz as glass writes it (ids default 0…N−1)");

  py::class_<ArapEnergy>(m, "ArapEnergy",
                         "E(X | V) = Σ_i Σ_{j∈N(i)} w_ij ‖(x_i − x_j) − R_i (v_i − v_j)‖² with "
                         "optimal rotations R_i (Sorkine & Alexa 2007), exact derivatives")
      .def(py::init([](const MatrixX3d& V, const MatrixX3i& F, const std::string& weights) {
             const WeightType w = Weights(weights);
             CheckRest(V, F);
             return ArapEnergy(V, F, w);
           }),
           py::arg("V"), py::arg("F"), py::arg("weights") = "cotan",
           "V #V×3 rest positions, F #F×3; weights cotan | cotan-raw | uniform | mean-value")
      .def(
          "value",
          [](const ArapEnergy& e, const MatrixX3d& X) {
            CheckPose(X, e.num_vertices(), "X");
            return e.Value(X);
          },
          py::arg("X"), "E(X | V)")
      .def(
          "relative_value",
          [](const ArapEnergy& e, const MatrixX3d& X) {
            CheckPose(X, e.num_vertices(), "X");
            return e.RelativeValue(X);
          },
          py::arg("X"), "E(X | V) / Σ w ‖v_i − v_j‖²")
      .def(
          "gradient",
          [](const ArapEnergy& e, const MatrixX3d& X) {
            CheckPose(X, e.num_vertices(), "X");
            MatrixX3d g;
            e.Gradient(X, &g);
            return g;
          },
          py::arg("X"), "∇E at X, #V×3")
      .def(
          "hessian",
          [](const ArapEnergy& e, const MatrixX3d& X) {
            CheckPose(X, e.num_vertices(), "X");
            return e.Hessian(X);
          },
          py::arg("X"),
          "exact Hessian at X, scipy.sparse.csc_matrix 3#V×3#V, dof 3i+c (vertex i, axis c); "
          "symmetric, indefinite away from the minimum")
      .def_property_readonly("rest_norm", &ArapEnergy::rest_norm, "Σ w ‖v_i − v_j‖²");

  m.def(
      "local_global",
      [](const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& fixed,
         const MatrixX3d& targets, const MatrixX3d& X0, double tol, int max_iters,
         int anderson_depth, const std::string& weights) {
        LocalGlobalSolver s = Take(LocalGlobalSolver::Create(V, F, fixed, Weights(weights)));
        LocalGlobalOptions o;
        o.tolerance = tol;
        o.max_iterations = max_iters;
        o.anderson_depth = anderson_depth;
        return Solve(s, targets, X0, o);
      },
      py::arg("V"), py::arg("F"), py::arg("fixed"), py::arg("targets"), py::arg("X0"),
      py::arg("tol") = 1e-6, py::arg("max_iters") = 20000, py::arg("anderson_depth") = 0,
      py::arg("weights") = "cotan",
      "local-global ARAP (Anderson-accelerated when anderson_depth > 0): vertices `fixed` at "
      "`targets` (#fixed×3), X0 #V×3 start; stops at the exact relative gradient tol. "
      "Returns (X, report)");
  m.def(
      "newton",
      [](const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& fixed,
         const MatrixX3d& targets, const MatrixX3d& X0, double tol, int max_iters,
         const std::string& weights) {
        NewtonSolver s = Take(NewtonSolver::Create(V, F, fixed, Weights(weights)));
        NewtonOptions o;
        o.tolerance = tol;
        o.max_iterations = max_iters;
        return Solve(s, targets, X0, o);
      },
      py::arg("V"), py::arg("F"), py::arg("fixed"), py::arg("targets"), py::arg("X0"),
      py::arg("tol") = 1e-8, py::arg("max_iters") = 100, py::arg("weights") = "cotan",
      "Newton on the exact Hessian (hybrid with local-global bursts); returns (X, report)");
  m.def(
      "ceres",
      [](const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& fixed,
         const MatrixX3d& targets, const MatrixX3d& X0, int max_iters, const std::string& weights,
         const std::string& formulation, int warmup, double tol, const std::string& model) {
        CeresArapOptions o;
        if (formulation == "reduced")
          o.formulation = CeresArapOptions::Formulation::kReduced;
        else if (formulation != "joint")
          throw py::value_error("formulation must be 'joint' or 'reduced', not '" + formulation +
                                "'");
        if (model == "gauss-newton")
          o.reduced_model = CeresArapOptions::ReducedModel::kGaussNewton;
        else if (model != "projected")
          throw py::value_error("model must be 'projected' or 'gauss-newton', not '" + model + "'");
        CeresArapSolver s = Take(CeresArapSolver::Create(V, F, fixed, Weights(weights)));
        o.max_iterations = max_iters;
        o.local_global_warmup = warmup;
        o.gradient_tolerance = tol;
        o.threads = 1;
        return Solve(s, targets, X0, o);
      },
      py::arg("V"), py::arg("F"), py::arg("fixed"), py::arg("targets"), py::arg("X0"),
      py::arg("max_iters") = 50, py::arg("weights") = "cotan", py::arg("formulation") = "joint",
      py::arg("warmup") = 1000, py::arg("tol") = 1e-8, py::arg("model") = "projected",
      "ARAP as a Ceres Levenberg-Marquardt problem, one thread, stopped at relative gradient tol "
      "(the exact gradient): formulation 'joint' (positions and quaternions; a stop by Ceres' "
      "relative cost change above tol is reported as not converged) or 'reduced' (rotations "
      "eliminated; LM's matrix the rings' projected exact Hessians, model 'projected', or "
      "Gauss-Newton's, 'gauss-newton'), after up to `warmup` local-global steps to the same stop "
      "(0: from X0 itself); returns (X, report)");
  m.def(
      "project",
      [](const MatrixX3d& W, const MatrixX3i& F, const MatrixX3d& candidate, double tol,
         double reject, const std::string& solver) {
        ProjectionOptions o;
        o.tolerance = tol;
        o.reject_threshold = reject;
        o.solver = Take(ProjectionSolverFromName(solver));
        MatrixX3d X;
        ProjectionReport r;
        {
          py::gil_scoped_release release;
          r = ProjectShape(W, F, candidate, &X, o);
        }
        py::dict d;
        std::string outcome = ProjectionOutcomeName(r.outcome);
        for (char& c : outcome)
          if (c == ' ') c = '_';  // the manifest's tokens: already_feasible
        d["outcome"] = outcome;
        d["message"] = r.status.message();
        d["energy_before"] = r.energy_before;
        d["energy_after"] = r.energy_after;
        d["distance_to_candidate"] = r.distance_to_candidate;
        return py::make_tuple(std::move(X), d);
      },
      py::arg("W"), py::arg("F"), py::arg("candidate"), py::arg("tol") = 1e-5,
      py::arg("reject") = 1e-3, py::arg("solver") = "local-global",
      "the shape nearest to `candidate` whose relative energy w.r.t. W is <= tol; returns "
      "(X, report with outcome projected | already_feasible | rejected | failed)");

  m.def(
      "decimate",
      [](const MatrixX3d& V, const MatrixX3i& F, int vertices) {
        DecimationOptions o;
        o.target_vertices = vertices;
        Decimation d = Take(DecimateKeepingVertices(Mesh{V, F}, o));
        return py::make_tuple(std::move(d.low.V), std::move(d.low.F), d.to_original);
      },
      py::arg("V"), py::arg("F"), py::arg("vertices"),
      "decimation keeping a vertex subset: (V_low, F_low, to_original)");
  m.def(
      "transfer",
      [](const MatrixX3d& V, const MatrixX3i& F, const std::vector<int>& to_original,
         const MatrixX3i& low_faces, const py::array_t<double>& low_poses) {
        HighResTransfer t = Take(HighResTransfer::Create(Mesh{V, F}, to_original, low_faces));
        std::vector<MatrixX3d> low = Unstack(low_poses), high(low.size());
        for (size_t k = 0; k < low.size(); ++k) {
          const SolveReport r = t.Transfer(low[k], &high[k]);
          if (!r.status.ok() && r.status.code() != StatusCode::kNoConvergence) Raise(r.status);
        }
        return Stack(high);
      },
      py::arg("V"), py::arg("F"), py::arg("to_original"), py::arg("low_faces"),
      py::arg("low_poses"),
      "carries low-res poses (N×v×3) back to the high-res rest mesh V, F: N×V×3");

  py::class_<ShapeVae>(m, "ShapeVae", "the GLASS VAE of a glass model file (paper Sec. 3.2)")
      .def_static(
          "load", [](const std::string& path) { return Take(ShapeVae::Load(path)); },
          py::arg("path"), "a model file written by glass train / glass augment")
      .def_property_readonly("latent_dim", &ShapeVae::latent_dim)
      .def_property_readonly("num_vertices", &ShapeVae::num_vertices)
      .def_property_readonly("faces", [](const ShapeVae& v) { return MatrixX3i(v.faces()); })
      .def(
          "encode",
          [](const ShapeVae& v, const py::array_t<double>& poses) {
            return Take(v.Encode(Unstack(poses)));
          },
          py::arg("poses"), "code means, N×K, of poses N×V×3 (input units)")
      .def(
          "decode",
          [](const ShapeVae& v, const Eigen::MatrixXd& Z) {
            if (Z.rows() > 0 && Z.cols() != v.latent_dim())
              throw py::value_error("Z has " + std::to_string(Z.cols()) +
                                    " columns, K = " + std::to_string(v.latent_dim()));
            if (!Z.allFinite()) throw py::value_error("Z contains NaN or Inf");
            return Stack(v.Decode(Z));
          },
          py::arg("Z"), "poses N×V×3 (input units) of codes N×K")
      .def(
          "sample_codes",
          [](const ShapeVae& v, int count, uint64_t seed, double scale) {
            if (count < 0) throw py::value_error("count must be >= 0");
            return v.SampleCodes(count, seed, scale);
          },
          py::arg("count"), py::arg("seed") = 0, py::arg("scale") = 1.0,
          "codes z ~ N(0, scale² I), count×K, as glass sample draws them")
      .def(
          "latent_hessian",
          [](const ShapeVae& v, const Eigen::VectorXd& z) {
            if (z.size() != v.latent_dim())
              throw py::value_error("z has " + std::to_string(z.size()) +
                                    " entries, K = " + std::to_string(v.latent_dim()));
            return v.LatentHessian(z);
          },
          py::arg("z"),
          "H̄ = Jᵀ H J at z (K×K): the Hessian of the relative ARAP energy of D(z') w.r.t. D(z)");
}
