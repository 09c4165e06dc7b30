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
#include "common/limits.h"
#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "io/npz.h"
#include "io/text_arrays.h"
#include "vae/shape_vae.h"

namespace glass::cli {

namespace fs = std::filesystem;

namespace {

// A VAE command's spec: its name and summary, then --config, --device and --threads.
CommandSpec VaeSpec(const char* name, const char* summary) {
  CommandSpec spec;
  spec.name = name;
  spec.summary = summary;
  AddConfigFlags(&spec);
  spec.Option("threads", "T", "torch threads (0 = all cores)", "0");
  return spec;
}

Status CheckFormat(const std::string& format) {
  if (format == "obj" || format == "ply" || format == "off") return Status::Ok();
  return UsageError("--format '" + format + "': use obj, ply or off");
}

// <prefix><index>, zero-padded: the stems of the files WritePoses writes and their codes.csv ids.
std::vector<std::string> PoseIds(const std::string& prefix, int count) {
  std::vector<std::string> ids;
  const int digits = std::max<int>(4, static_cast<int>(std::to_string(count).size()));
  for (int i = 0; i < count; ++i) {
    std::string id = std::to_string(i);
    ids.push_back(prefix + std::string(digits - id.size(), '0') + id);
  }
  return ids;
}

// Writes poses as DIR/<id>.<format> (ids from PoseIds).
Status WritePoses(const std::string& dir, const std::string& prefix,
                  const std::vector<MatrixX3d>& poses, const MatrixX3i& F,
                  const std::string& format) {
  GLASS_RETURN_IF_ERROR(MakeDir(dir));
  const std::vector<std::string> ids = PoseIds(prefix, static_cast<int>(poses.size()));
  for (size_t i = 0; i < poses.size(); ++i)
    GLASS_RETURN_IF_ERROR(WriteMesh(dir + "/" + ids[i] + "." + format, {poses[i], F}));
  return Status::Ok();
}

Result<ShapeVae> LoadModel(const Args& a, const GlassConfig& c) {
  Result<std::string> path = a.Require("model");
  if (!path.ok()) return path.status();
  return ShapeVae::Load(*path, c.train.device);
}

// Parses argv, loads --config and applies the shared flags.
Status Setup(const std::vector<std::string>& argv, const CommandSpec& spec, Args* args,
             GlassConfig* config) {
  Result<Args> a = Args::Parse(argv, spec);
  if (!a.ok()) return a.status();
  Result<GlassConfig> c = LoadGlassConfig(*a);
  if (!c.ok()) return c.status();
  GLASS_RETURN_IF_ERROR(ApplyTrainFlags(*a, &*c));
  *args = *a;
  *config = *c;
  return Status::Ok();
}

// --format F of the mesh writers and --npz.
void AddFormatFlag(CommandSpec* spec) {
  spec->Option("format", "obj|ply|off", "mesh file format", "obj");
  spec->Switch("npz", "also write OUT/shapes.npz: every shape as one numpy archive (ids 0…N−1)");
}

// OUT/shapes.npz when --npz was given.
Status MaybeWriteNpz(const Args& a, const std::string& dir, std::vector<MatrixX3d> shapes,
                     const MatrixX3i& F) {
  if (!a.Has("npz")) return Status::Ok();
  return WriteShapesNpz(dir + "/shapes.npz", NumberedShapes(std::move(shapes), F));
}

}  // namespace

CommandSpec TrainSpec() {
  CommandSpec spec = VaeSpec(
      "train",
      "trains the VAE (reconstruction + batch Gaussian + sigma·ARAPReg) on the poses of DIR; "
      "progress per epoch; Ctrl-C stops after saving the last epoch");
  spec.Required("data", "DIR", "the training poses (folder, list or file)");
  spec.Required("out", "MODEL", "model file (MODEL.config.json gets the resolved config)");
  const GlassConfig defaults;
  AddTrainFlags(defaults, &spec);
  spec.Option("seed", "S", "weights and shuffling (train.seed)",
              std::to_string(defaults.train.seed));
  spec.Option("init", "MODEL", "warm start from a model (its architecture is kept)");
  spec.Option("limp", "W", "LIMP-ARAP loss weight (train.limp_weight, the paper's baseline iv)",
              FormatNumber(defaults.train.limp_weight));
  return spec;
}

int RunTrain(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s = Setup(argv, TrainSpec(), &a, &c); !s.ok()) return Fail(s);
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

CommandSpec SampleSpec() {
  CommandSpec spec =
      VaeSpec("sample", "decodes z ~ N(0, scale² I): OUT/sample_0000.obj … and OUT/codes.csv");
  spec.Required("model", "MODEL", "model file");
  spec.Option("count", "N", "samples (at most 10^6 and 4 GB of shapes)", "10");
  spec.Required("out", "DIR", "output folder");
  spec.Option("seed", "S", "sampling seed", "0");
  spec.Option("scale", "S", "standard deviation of the codes", "1");
  AddFormatFlag(&spec);
  return spec;
}

int RunSample(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s = Setup(argv, SampleSpec(), &a, &c); !s.ok()) return Fail(s);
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
  if (Status s = CheckShapeSetFits("--count", *count, model->num_vertices()); !s.ok())
    return Fail(UsageError(s.message() + " (sample in parts: several --seed values)"));
  SetVaeThreads(c.train.threads);
  const Eigen::MatrixXd Z = model->SampleCodes(*count, static_cast<uint64_t>(*seed), *scale);
  const std::vector<MatrixX3d> decoded = model->Decode(Z);
  if (Status s = WritePoses(*out, "sample_", decoded, model->faces(), format); !s.ok())
    return Fail(s);
  if (Status s = MaybeWriteNpz(a, *out, decoded, model->faces()); !s.ok()) return Fail(s);
  if (Status s =
          WriteFileAtomic(*out + "/codes.csv", FormatCodesCsv({PoseIds("sample_", *count), Z}));
      !s.ok())
    return Fail(s);
  std::printf("wrote %d samples (z ~ N(0, %g^2 I), seed %d) to %s\n", *count, *scale, *seed,
              out->c_str());
  return 0;
}

CommandSpec InterpolateSpec() {
  CommandSpec spec = VaeSpec(
      "interpolate",
      "decodes N codes on the segment between the codes of meshes A and B (endpoints included)");
  spec.Required("model", "MODEL", "model file");
  spec.Required("from", "A", "first endpoint mesh");
  spec.Required("to", "B", "last endpoint mesh");
  spec.Option("frames", "N", "frames, endpoints included (>= 2)", "10");
  spec.Required("out", "DIR", "output folder (frame_0000.obj …, codes.csv)");
  AddFormatFlag(&spec);
  return spec;
}

int RunInterpolate(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s = Setup(argv, InterpolateSpec(), &a, &c); !s.ok()) return Fail(s);
  Result<int> frames = a.GetInt("frames", 10);
  if (!frames.ok()) return Fail(frames.status());
  if (*frames < 2) return Fail(UsageError("--frames must be >= 2 (the endpoints included)"));
  const std::string format = a.Get("format", "obj");
  if (Status s = CheckFormat(format); !s.ok()) return Fail(s);
  Result<ShapeVae> model = LoadModel(a, c);
  if (!model.ok()) return Fail(model.status());
  // Every frame is decoded in memory before it is written.
  if (Status s = CheckShapeSetFits("--frames", *frames, model->num_vertices()); !s.ok())
    return Fail(UsageError(s.message()));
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
  const std::vector<MatrixX3d> decoded = model->Decode(Z);
  if (Status s = WritePoses(out, "frame_", decoded, model->faces(), format); !s.ok())
    return Fail(s);
  if (Status s = MaybeWriteNpz(a, out, decoded, model->faces()); !s.ok()) return Fail(s);
  if (Status s =
          WriteFileAtomic(out + "/codes.csv", FormatCodesCsv({PoseIds("frame_", *frames), Z}));
      !s.ok())
    return Fail(s);
  std::printf("wrote %d frames from %s to %s into %s\n", *frames, a.Get("from").c_str(),
              a.Get("to").c_str(), out.c_str());
  return 0;
}

CommandSpec EncodeSpec() {
  CommandSpec spec =
      VaeSpec("encode", "code means of every mesh of DIR (or one file), one codes.csv row each");
  spec.Required("model", "MODEL", "model file");
  spec.Required("data", "DIR", "meshes (folder, list or file)");
  spec.Required("out", "CSV", "codes file (id = the mesh's file stem)");
  return spec;
}

int RunEncode(const std::vector<std::string>& argv) {
  Args a;
  GlassConfig c;
  if (Status s = Setup(argv, EncodeSpec(), &a, &c); !s.ok()) return Fail(s);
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
  Codes codes{{}, *Z};
  for (const std::string& f : data->files) codes.ids.push_back(Stem(f));
  if (Status s = WriteFileAtomic(a.Get("out"), FormatCodesCsv(codes)); !s.ok()) return Fail(s);
  std::printf("encoded %d shapes to %s (K = %d)\n", data->num_poses(), a.Get("out").c_str(),
              model->latent_dim());
  return 0;
}

}  // namespace glass::cli
