// glass train / sample / interpolate / encode: the VAE of paper Sec. 3.2 from the command line.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/config.h"
#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "vae/shape_vae.h"

namespace glass::cli {

namespace fs = std::filesystem;

namespace {

// Options every VAE command accepts.
const std::set<std::string> kCommonOptions = {"config", "device", "threads"};

std::set<std::string> With(std::set<std::string> s, std::initializer_list<const char*> more) {
  for (const char* m : more) s.insert(m);
  return s;
}

Status CheckFormat(const std::string& format) {
  if (format == "obj" || format == "ply" || format == "off") return Status::Ok();
  return UsageError("--format '" + format + "': use obj, ply or off");
}

// Writes poses as DIR/<prefix><index>.<format>, zero-padded.
Status WritePoses(const std::string& dir, const std::string& prefix,
                  const std::vector<MatrixX3d>& poses, const MatrixX3i& F,
                  const std::string& format) {
  GLASS_RETURN_IF_ERROR(MakeDir(dir));
  const int digits = std::max<int>(4, static_cast<int>(std::to_string(poses.size()).size()));
  for (size_t i = 0; i < poses.size(); ++i) {
    std::string id = std::to_string(i);
    id = std::string(digits - id.size(), '0') + id;
    GLASS_RETURN_IF_ERROR(WriteMesh(dir + "/" + prefix + id + "." + format, {poses[i], F}));
  }
  return Status::Ok();
}

// "name,z0,…" rows with a header, codes written losslessly.
std::string CodesCsv(const std::vector<std::string>& names, const Eigen::MatrixXd& Z) {
  std::ostringstream out;
  out.precision(17);
  out << "name";
  for (Eigen::Index k = 0; k < Z.cols(); ++k) out << ",z" << k;
  out << "\n";
  for (Eigen::Index i = 0; i < Z.rows(); ++i) {
    out << names[i];
    for (Eigen::Index k = 0; k < Z.cols(); ++k) out << "," << Z(i, k);
    out << "\n";
  }
  return out.str();
}

Result<ShapeVae> LoadModel(const Args& a, const GlassConfig& c) {
  Result<std::string> path = a.Require("model");
  if (!path.ok()) return path.status();
  return ShapeVae::Load(*path, c.train.device);
}

// Parses argv, loads --config and applies the shared flags.
Status Setup(const std::vector<std::string>& argv, const std::set<std::string>& options,
             const std::set<std::string>& flags, Args* args, GlassConfig* config) {
  Result<Args> a = Args::Parse(argv, options, flags);
  if (!a.ok()) return a.status();
  Result<GlassConfig> c = LoadGlassConfig(*a);
  if (!c.ok()) return c.status();
  GLASS_RETURN_IF_ERROR(ApplyTrainFlags(*a, &*c));
  *args = *a;
  *config = *c;
  return Status::Ok();
}

}  // namespace

int RunTrain(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s = Setup(argv,
                       With(kCommonOptions, {"data", "out", "epochs", "latent", "sigma",
                                             "architecture", "batch", "lr", "seed", "patience",
                                             "energy-samples", "energy-probes", "init", "limp"}),
                       {}, &a, &c);
      !s.ok())
    return Fail(s);
  for (const char* req : {"data", "out"})
    if (!a.Has(req))
      return Fail(UsageError(
          std::string("glass train: missing --") + req +
          "\nusage: glass train --data DIR --out MODEL [--config FILE] [--epochs N] [--latent K] "
          "[--sigma S] [--limp W] [--init MODEL]"));
  Result<Dataset> data = LoadDataset(a.Get("data"));
  if (!data.ok()) return Fail(data.status());
  for (const std::string& w : data->warnings) std::cerr << "glass train: warning: " << w << "\n";
  Result<ShapeVae> model = Status(StatusCode::kInvalidArgument, "unset");
  if (a.Has("init")) {
    model = ShapeVae::Load(a.Get("init"), c.train.device);
    if (!model.ok()) return Fail(model.status());
    if (model->num_vertices() != data->num_vertices() || model->faces().rows() != data->F.rows() ||
        model->faces() != data->F)
      return Fail(InvalidArgument(a.Get("init") + ": the model's mesh differs from " +
                                  a.Get("data") + " (" + std::to_string(model->num_vertices()) +
                                  " vs " + std::to_string(data->num_vertices()) + " vertices)"));
    std::cerr << "glass train: warm start from " << a.Get("init") << " (" << model->epochs_trained()
              << " epochs); its architecture is kept\n";
  } else {
    Result<Normalization> norm = FitBoundingBox(data->poses);
    if (!norm.ok()) return Fail(norm.status());
    model =
        ShapeVae::Create(c.vae, data->F, data->num_vertices(), *norm, c.train.seed, c.train.device);
    if (!model.ok()) return Fail(model.status());
  }
  const std::string out = a.Get("out");
  if (fs::path(out).has_parent_path())
    if (Status s = MakeDir(fs::path(out).parent_path().string()); !s.ok()) return Fail(s);
  std::cerr << "glass train: " << data->num_poses() << " shapes of " << data->num_vertices()
            << " vertices, K = " << model->latent_dim() << ", sigma = " << c.train.sigma
            << ", up to " << c.train.epochs << " epochs\n";
  const StopSignals signals;  // Ctrl-C stops cleanly from here on
  Result<TrainSummary> r = model->Train(
      data->poses, c.train,
      [](const EpochReport& e) {
        char limp[32] = "";
        if (e.limp > 0) std::snprintf(limp, sizeof limp, "  limp %.4e", e.limp);
        std::fprintf(
            stderr, "epoch %d/%d  rec %.4e  gauss %.4e  energy %.4e%s  total %.4e  %.2fs  ETA %s\n",
            e.epoch, e.epochs, e.reconstruction, e.gaussian, e.energy, limp, e.total, e.seconds,
            FormatDuration(e.eta_seconds).c_str());
        return true;
      },
      out, StopSignals::flag());
  if (!r.ok()) return Fail(r.status());
  if (Status s = WriteFileAtomic(out + ".config.json", DumpGlassConfig(c)); !s.ok()) return Fail(s);
  std::printf("trained %d epochs in %s (%s): reconstruction %.4e; model %s\n", r->epochs_run,
              FormatDuration(r->seconds).c_str(),
              r->interrupted     ? "interrupted"
              : r->early_stopped ? "early stop"
                                 : "all epochs",
              r->last.reconstruction, out.c_str());
  return r->interrupted ? 130 : 0;
}

int RunSample(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s =
          Setup(argv, With(kCommonOptions, {"model", "count", "out", "seed", "scale", "format"}),
                {}, &a, &c);
      !s.ok())
    return Fail(s);
  Result<std::string> out = a.Require("out");
  if (!out.ok()) return Fail(out.status());
  Result<int> count = a.GetInt("count", 10);
  if (!count.ok()) return Fail(count.status());
  // Every sample is decoded in memory before it is written: bound the count first.
  if (*count < 1 || *count > 1000000)
    return Fail(UsageError("--count " + std::to_string(*count) + ": must be in [1, 1000000]"));
  Result<int> seed = a.GetInt("seed", 0);
  if (!seed.ok()) return Fail(seed.status());
  Result<double> scale = a.GetPositive("scale", 1.0);
  if (!scale.ok()) return Fail(scale.status());
  const std::string format = a.Get("format", "obj");
  if (Status s = CheckFormat(format); !s.ok()) return Fail(s);
  Result<ShapeVae> model = LoadModel(a, c);
  if (!model.ok()) return Fail(model.status());
  const double bytes = 24.0 * *count * static_cast<double>(model->num_vertices());
  if (bytes > 4e9)
    return Fail(UsageError("--count " + std::to_string(*count) + ": " + std::to_string(*count) +
                           " decoded shapes of " + std::to_string(model->num_vertices()) +
                           " vertices need " + std::to_string(static_cast<long long>(bytes / 1e9)) +
                           " GB; sample at most 4 GB at a time (several --seed values)"));
  SetVaeThreads(c.train.threads);
  const Eigen::MatrixXd Z = model->SampleCodes(*count, static_cast<uint64_t>(*seed), *scale);
  if (Status s = WritePoses(*out, "sample_", model->Decode(Z), model->faces(), format); !s.ok())
    return Fail(s);
  std::vector<std::string> names;
  for (int i = 0; i < *count; ++i) names.push_back("sample_" + std::to_string(i));
  if (Status s = WriteFileAtomic(*out + "/codes.csv", CodesCsv(names, Z)); !s.ok()) return Fail(s);
  std::printf("wrote %d samples (z ~ N(0, %g^2 I), seed %d) to %s\n", *count, *scale, *seed,
              out->c_str());
  return 0;
}

int RunInterpolate(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s =
          Setup(argv, With(kCommonOptions, {"model", "from", "to", "frames", "out", "format"}), {},
                &a, &c);
      !s.ok())
    return Fail(s);
  for (const char* req : {"model", "from", "to", "out"})
    if (!a.Has(req))
      return Fail(UsageError(std::string("glass interpolate: missing --") + req +
                             "\nusage: glass interpolate --model MODEL --from A --to B "
                             "--frames N --out DIR"));
  Result<int> frames = a.GetInt("frames", 10);
  if (!frames.ok()) return Fail(frames.status());
  if (*frames < 2) return Fail(UsageError("--frames must be >= 2 (the endpoints included)"));
  const std::string format = a.Get("format", "obj");
  if (Status s = CheckFormat(format); !s.ok()) return Fail(s);
  Result<ShapeVae> model = LoadModel(a, c);
  if (!model.ok()) return Fail(model.status());
  SetVaeThreads(c.train.threads);
  std::vector<MatrixX3d> ends;
  for (const char* key : {"from", "to"}) {
    Result<Dataset> d = LoadDatasetFiles({a.Get(key)});
    if (!d.ok()) return Fail(d.status());
    if (Status s = CheckSameTopology(d->mesh(0), a.Get(key), model->faces(), model->num_vertices(),
                                     a.Get("model"));
        !s.ok())
      return Fail(s);
    ends.push_back(d->poses[0]);
  }
  Result<Eigen::MatrixXd> codes = model->Encode(ends);
  if (!codes.ok()) return Fail(codes.status());
  const Eigen::MatrixXd Z = ShapeVae::InterpolateCodes(codes->row(0), codes->row(1), *frames);
  const std::string out = a.Get("out");
  if (Status s = WritePoses(out, "frame_", model->Decode(Z), model->faces(), format); !s.ok())
    return Fail(s);
  std::vector<std::string> names;
  for (int i = 0; i < *frames; ++i) names.push_back("frame_" + std::to_string(i));
  if (Status s = WriteFileAtomic(out + "/codes.csv", CodesCsv(names, Z)); !s.ok()) return Fail(s);
  std::printf("wrote %d frames from %s to %s into %s\n", *frames, a.Get("from").c_str(),
              a.Get("to").c_str(), out.c_str());
  return 0;
}

int RunEncode(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s = Setup(argv, With(kCommonOptions, {"model", "data", "out"}), {}, &a, &c); !s.ok())
    return Fail(s);
  for (const char* req : {"model", "data", "out"})
    if (!a.Has(req))
      return Fail(UsageError(std::string("glass encode: missing --") + req +
                             "\nusage: glass encode --model MODEL --data DIR --out codes.csv"));
  Result<ShapeVae> model = LoadModel(a, c);
  if (!model.ok()) return Fail(model.status());
  SetVaeThreads(c.train.threads);
  Result<Dataset> data = Inputs(a.Get("data"));
  if (!data.ok()) return Fail(data.status());
  if (Status s = CheckSameTopology(data->mesh(0), data->files[0], model->faces(),
                                   model->num_vertices(), a.Get("model"));
      !s.ok())
    return Fail(s);
  Result<Eigen::MatrixXd> Z = model->Encode(data->poses);
  if (!Z.ok()) return Fail(Z.status());
  std::vector<std::string> names;
  for (const std::string& f : data->files) names.push_back(Stem(f));
  if (Status s = WriteFileAtomic(a.Get("out"), CodesCsv(names, *Z)); !s.ok()) return Fail(s);
  std::printf("encoded %d shapes to %s (K = %d)\n", data->num_poses(), a.Get("out").c_str(),
              model->latent_dim());
  return 0;
}

}  // namespace glass::cli
