// glass eval: the paper's metrics of a generated set (a glass augment run, a folder of meshes, or
// a model sampled at a given scale) against a holdout set.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "augment/run.h"
#include "augment/run_folder.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "common/limits.h"
#include "eval/baselines.h"
#include "eval/evaluate.h"
#include "eval/latent_metrics.h"
#include "eval/metrics.h"
#include "io/atomic_file.h"
#include "io/config.h"
#include "io/mesh_io.h"
#include "resolution/decimate.h"
#include "vae/shape_vae.h"

namespace glass::cli {

namespace fs = std::filesystem;

namespace {

Result<std::vector<int>> ParseList(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    try {
      size_t used = 0;
      out.push_back(std::stoi(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      return UsageError("--keyframes '" + text + "': not a comma-separated list of indices");
    }
  }
  return out;
}

// The holdout at the generated set's resolution: as is, or restricted to the decimation map.
Result<std::vector<MatrixX3d>> AtResolution(const Dataset& d, int vertices,
                                            const std::string& map_path, const std::string& name) {
  if (d.num_vertices() == vertices) return d.poses;
  if (map_path.empty() || !fs::exists(map_path))
    return InvalidArgument(name + " has " + std::to_string(d.num_vertices()) +
                           " vertices, the generated shapes " + std::to_string(vertices) +
                           " (give --map MAP to restrict it to the decimation's vertices)");
  Result<std::vector<int>> map = ReadIndexMap(map_path);
  if (!map.ok()) return map.status();
  if (static_cast<int>(map->size()) != vertices)
    return InvalidArgument(map_path + " maps " + std::to_string(map->size()) +
                           " vertices, the generated shapes have " + std::to_string(vertices));
  for (int v : *map)
    if (v >= d.num_vertices())
      return InvalidArgument(map_path + " indexes vertex " + std::to_string(v) + " beyond " + name +
                             "'s " + std::to_string(d.num_vertices()));
  std::vector<MatrixX3d> out;
  for (const MatrixX3d& P : d.poses) out.push_back(RestrictToSubset(P, *map));
  return out;
}

}  // namespace

CommandSpec EvalSpec() {
  CommandSpec spec;
  spec.name = "eval";
  spec.summary =
      "the paper's metrics of a generated set against a holdout: coverage, generation smoothness; "
      "with a model and landmarks, interpolation and extrapolation scores, novelty";
  spec.Required("generated", "RUN|DIR|MODEL",
                "a glass augment run folder, a folder of meshes, or a model file (sampled)");
  spec.Required("holdout", "DIR", "the held-out true poses");
  spec.Option("landmarks", "DIR", "landmarks (a run's own by default): their coverage, novelty");
  spec.Option("map", "MAP", "decimation map restricting a full-resolution holdout",
              "the run's map.txt");
  spec.Option("samples", "N", "decodes of a model's z ~ N(0, scale² I)", "2000");
  spec.Option("scale", "S", "sampling scale of those decodes", "0.1");
  spec.Option("seed", "S", "sampling seed", "0");
  spec.Option("sequence", "DIR", "a keyframe sequence (with --keyframes): in-between errors");
  spec.Option("keyframes", "I,J,…", "indices of the sequence's keyframes");
  spec.Option("alignment", "none|rigid",
              "poses compared as normalised (the paper's metric) or after the least-squares "
              "rotation of each generated pose onto each holdout pose (orientation ignored), for "
              "coverage and novelty",
              "none");
  spec.Option("smoothness-scale", "diagonal|area",
              "each pose at unit bounding-box diagonal (the paper's metric) or at unit surface "
              "area (the curvature alone, blind to the pose's extent) for every smoothness",
              "diagonal");
  spec.Option("out", "FILE", "also write the metrics as JSON");
  spec.Option("threads", "T", "worker threads (0 = all cores)", "0");
  return spec;
}

int RunEval(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, EvalSpec());
  if (!a.ok()) return Fail(a.status());
  Result<int> samples = a->GetInt("samples", 2000);
  Result<double> scale = a->GetPositive("scale", 0.1);
  Result<int> seed = a->GetInt("seed", 0);
  Result<int> threads = a->GetInt("threads", 0);
  for (const Status& s : {samples.status(), scale.status(), seed.status(), threads.status()})
    if (!s.ok()) return Fail(s);
  if (*samples < 1) return Fail(UsageError("--samples must be >= 1"));
  if (Status s = CheckThreadCount("--threads", *threads); !s.ok())
    return Fail(UsageError(s.message()));
  Alignment alignment = Alignment::kNone;
  if (std::string valid;
      !FindEnum(a->Get("alignment", "none"), AlignmentNames(), &alignment, &valid))
    return Fail(UsageError("--alignment '" + a->Get("alignment") + "': not one of " + valid));
  SmoothnessScale smoothness_scale = SmoothnessScale::kDiagonal;
  if (std::string valid; !FindEnum(a->Get("smoothness-scale", "diagonal"), SmoothnessScaleNames(),
                                   &smoothness_scale, &valid))
    return Fail(
        UsageError("--smoothness-scale '" + a->Get("smoothness-scale") + "': not one of " + valid));
  SetVaeThreads(*threads);

  // The generated set, and the model and landmarks that come with it.
  const std::string gen = a->Get("generated");
  std::vector<MatrixX3d> generated;
  MatrixX3i F;
  Result<ShapeVae> model = Status(StatusCode::kInvalidArgument, "no model");
  std::vector<MatrixX3d> landmarks;
  std::string map_path = a->Get("map"), kind;
  if (RunFolder::IsRun(gen)) {
    const RunFolder run(gen);
    Result<Dataset> d = LoadDataset(run.shapes());
    if (!d.ok()) return Fail(d.status());
    generated = d->poses;
    F = d->F;
    kind = "augmented set";
    if (fs::exists(run.model())) model = ShapeVae::Load(run.model());
    Result<std::vector<std::string>> sources = run.ReadLandmarkSources();
    if (!sources.ok()) return Fail(sources.status());
    const int count = std::min(static_cast<int>(sources->size()), d->num_poses());
    landmarks.assign(d->poses.begin(), d->poses.begin() + count);
    if (map_path.empty() && fs::exists(run.map())) map_path = run.map();
  } else if (fs::is_directory(gen) || IsBuiltinDataset(gen)) {
    Result<Dataset> d = Inputs(gen);
    if (!d.ok()) return Fail(d.status());
    generated = d->poses;
    F = d->F;
    kind = IsBuiltinDataset(gen) ? "built-in dataset" : "folder";
  } else {
    model = ShapeVae::Load(gen);
    if (!model.ok()) return Fail(model.status());
    // Every sample is decoded in memory before it is scored.
    if (Status s = CheckShapeSetFits("--samples", *samples, model->num_vertices()); !s.ok())
      return Fail(UsageError(s.message()));
    generated = model->Decode(model->SampleCodes(*samples, static_cast<uint64_t>(*seed), *scale));
    F = model->faces();
    kind = "model samples, z ~ N(0, " + std::to_string(*scale) + "^2 I)";
  }
  if (a->Has("landmarks")) {
    Result<Dataset> d = Inputs(a->Get("landmarks"));
    if (!d.ok()) return Fail(d.status());
    Result<std::vector<MatrixX3d>> l =
        AtResolution(*d, static_cast<int>(generated[0].rows()), map_path, a->Get("landmarks"));
    if (!l.ok()) return Fail(l.status());
    landmarks = *l;
  }
  Result<Dataset> holdout_data = Inputs(a->Get("holdout"));
  if (!holdout_data.ok()) return Fail(holdout_data.status());
  Result<std::vector<MatrixX3d>> holdout = AtResolution(
      *holdout_data, static_cast<int>(generated[0].rows()), map_path, a->Get("holdout"));
  if (!holdout.ok()) return Fail(holdout.status());

  // The keyframe sequence first: a bad --sequence or --keyframes fails before the long metrics.
  std::optional<SequenceMetrics> sequence;
  if (a->Has("sequence") != a->Has("keyframes"))
    return Fail(UsageError("--sequence and --keyframes go together"));
  if (a->Has("sequence")) {
    if (!model.ok())
      return Fail(
          UsageError("--sequence needs a model (a run folder with model.vae or a "
                     "model file as --generated)"));
    Result<std::vector<int>> keys = ParseList(a->Get("keyframes"));
    if (!keys.ok()) return Fail(keys.status());
    Result<Dataset> seq = Inputs(a->Get("sequence"));
    if (!seq.ok()) return Fail(seq.status());
    Result<std::vector<MatrixX3d>> frames =
        AtResolution(*seq, model->num_vertices(), map_path, a->Get("sequence"));
    if (!frames.ok()) return Fail(frames.status());
    Result<SequenceMetrics> sm = SequenceScores(*model, *frames, *keys);
    if (!sm.ok()) return Fail(sm.status());
    sequence = *sm;
  }

  ConfigNode json;
  json.Write("generated", gen);
  json.Write("generated_kind", kind);
  json.Write("holdout", a->Get("holdout"));
  std::printf("generated: %s (%s, %zu shapes of %ld vertices)\n", gen.c_str(), kind.c_str(),
              generated.size(), static_cast<long>(generated[0].rows()));
  Result<MethodMetrics> m = EvaluateMethod(generated, F, *holdout, model.ok() ? &*model : nullptr,
                                           landmarks, *threads, {}, alignment, smoothness_scale);
  if (!m.ok()) return Fail(m.status());
  std::printf("coverage %.6g  (holdout %zu, mean per-vertex distance at unit diagonal%s)\n",
              m->coverage, holdout->size(),
              alignment == Alignment::kRigid ? ", each pair rigidly aligned" : "");
  if (!m->coverage_nearest.empty()) {  // the pose that weighs most on the coverage
    const size_t far = std::max_element(m->coverage_nearest.begin(), m->coverage_nearest.end()) -
                       m->coverage_nearest.begin();
    const std::string name = far < holdout_data->files.size()
                                 ? fs::path(holdout_data->files[far]).filename().string()
                                 : std::to_string(far);
    std::printf("farthest holdout shape: %s at %.6g\n", name.c_str(), m->coverage_nearest[far]);
  }
  const char* scale_note =
      smoothness_scale == SmoothnessScale::kArea ? " (each pose at unit area)" : "";
  std::printf("generation smoothness %.6g%s\n", m->generation_smoothness, scale_note);
  std::printf(
      "extent (diagonal / sqrt(area) per shape): min %.4g, median %.4g, mean %.4g, max %.4g\n",
      m->extent.min, m->extent.median, m->extent.mean, m->extent.max);
  if (m->has_landmarks)
    std::printf(
        "landmarks alone: coverage %.6g; novelty: median %.4g, max %.4g to the nearest landmark "
        "(%d copies of landmarks; landmark spacing %.4g)\n",
        m->landmarks_coverage, m->novelty.median, m->novelty.max, m->novelty.copies,
        m->novelty.spacing);
  if (m->has_interpolation)
    for (bool extrapolate : {false, true}) {
      const InterpolationMetrics& r = extrapolate ? m->extrapolation : m->interpolation;
      std::printf("%s (%d pairs): frame std %.6g  ARAP %.6g  smoothness %.6g%s\n",
                  extrapolate ? "extrapolation" : "interpolation", r.pairs, r.frame_std, r.arap,
                  r.smoothness, scale_note);
    }
  m->Write(&json);
  if (sequence) {
    std::printf("sequence (%d frames predicted): interpolation error %.6g  reconstruction %.6g\n",
                sequence->excluded, sequence->interpolation_error, sequence->reconstruction_error);
    json.Write("sequence_excluded", sequence->excluded);
    json.Write("sequence_interpolation_error", sequence->interpolation_error);
    json.Write("sequence_reconstruction_error", sequence->reconstruction_error);
  }
  if (a->Has("out")) {
    if (Status s = WriteFileAtomic(a->Get("out"), json.Dump() + "\n"); !s.ok()) return Fail(s);
    std::printf("wrote %s\n", a->Get("out").c_str());
  }
  return 0;
}

CommandSpec BaselineSpec() {
  CommandSpec spec;
  spec.name = "baseline";
  spec.summary =
      "a baseline's training set: the landmarks (landmark_*.obj) and N shapes (shape_*.obj) spread "
      "over all landmark pairs";
  spec.Required("method", "interp|interp-energy|arap-interp",
                "linear, energy-minimised or ARAP interpolation");
  spec.Required("data", "DIR", "the landmark poses");
  spec.Required("count", "N", "interpolants to write");
  spec.Required("out", "DIR", "output folder");
  spec.notes = "Train its VAE with glass train --data DIR --sigma 0.";
  return spec;
}

int RunBaseline(const std::vector<std::string>& argv) {
  Result<Args> a = Args::Parse(argv, BaselineSpec());
  if (!a.ok()) return Fail(a.status());
  Result<int> count = a->GetInt("count", 0);
  if (!count.ok()) return Fail(count.status());
  if (*count < 1) return Fail(UsageError("--count must be >= 1"));
  const std::string method = a->Get("method");
  ShapeBaseline which;
  std::string valid;
  if (!FindEnum(method, ShapeBaselineNames(), &which, &valid))
    return Fail(UsageError("--method '" + method + "': use one of " + valid));
  Result<Dataset> data = Inputs(a->Get("data"));
  if (!data.ok()) return Fail(data.status());
  if (data->num_poses() < 2)
    return Fail(InvalidArgument(a->Get("data") + ": interpolation baselines need two landmarks"));
  // Every shape is made in memory before it is written.
  if (Status s = CheckShapeSetFits("--count", *count, data->num_vertices()); !s.ok())
    return Fail(UsageError(s.message()));
  Result<std::vector<MatrixX3d>> shapes = BaselineShapes(which, data->poses, data->F, *count);
  if (!shapes.ok()) return Fail(shapes.status());
  const std::string out = a->Get("out");
  if (Status s = MakeDir(out); !s.ok()) return Fail(s);
  auto name = [](const char* prefix, int i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%06d.obj", prefix, i);
    return std::string(buf);
  };
  for (int i = 0; i < data->num_poses(); ++i)
    if (Status s = WriteMesh(out + "/" + name("landmark_", i), data->mesh(i)); !s.ok())
      return Fail(s);
  for (size_t i = 0; i < shapes->size(); ++i)
    if (Status s =
            WriteMesh(out + "/" + name("shape_", static_cast<int>(i)), {(*shapes)[i], data->F});
        !s.ok())
      return Fail(s);
  std::printf(
      "%s: %d landmarks + %zu shapes in %s (train the baseline VAE with glass train "
      "--data %s --sigma 0)\n",
      method.c_str(), data->num_poses(), shapes->size(), out.c_str(), out.c_str());
  return 0;
}

}  // namespace glass::cli
