#include "compare/compare.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "augment/run.h"
#include "augment/run_folder.h"
#include "common/format.h"
#include "common/limits.h"
#include "eval/baselines.h"
#include "eval/evaluate.h"
#include "io/atomic_file.h"
#include "io/dataset.h"
#include "io/mesh_io.h"
#include "io/normalization.h"
#include "io/owned_folder.h"
#include "resolution/decimate.h"
#include "vae/shape_vae.h"

namespace glass {

namespace fs = std::filesystem;

namespace {

std::string MethodName(CompareMethod m) {
  for (const auto& [n, e] : CompareMethodNames())
    if (e == m) return n;
  return "?";
}

// The column headings of the paper.
std::string Heading(CompareMethod m) {
  switch (m) {
    case CompareMethod::kLandmarks:
      return "Landmarks";
    case CompareMethod::kHoldout:
      return "Holdout";
    case CompareMethod::kVanilla:
      return "Vanilla VAE";
    case CompareMethod::kInterp:
      return "+Interpolation";
    case CompareMethod::kInterpEnergy:
      return "+Interp. +Energy";
    case CompareMethod::kLimp:
      return "LIMP-ARAP";
    case CompareMethod::kDeepMcmc:
      return "Deep-MCMC";
    case CompareMethod::kArapInterp:
      return "+ARAP SI";
    case CompareMethod::kGlass:
      return "GLASS";
    case CompareMethod::kDeform:
      return "(2) +L_deform";
    case CompareMethod::kPerturb:
      return "(3) +perturb";
    case CompareMethod::kDeformPerturb:
      return "(4) (2)+perturb";
    case CompareMethod::kPerturbProject:
      return "(5) (3)+project";
  }
  return "?";
}

bool IsAugmentMethod(CompareMethod m) {
  return m == CompareMethod::kGlass || m == CompareMethod::kPerturb ||
         m == CompareMethod::kDeformPerturb || m == CompareMethod::kPerturbProject;
}

std::string Id(int i) { return PaddedId(i); }

Status WriteSet(const std::string& dir, const std::vector<MatrixX3d>& poses, const MatrixX3i& F) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return IoError(dir + ": cannot create folder (" + ec.message() + ")");
  for (size_t i = 0; i < poses.size(); ++i)
    GLASS_RETURN_IF_ERROR(WriteMesh(dir + "/" + Id(static_cast<int>(i)) + ".obj", {poses[i], F}));
  return Status::Ok();
}

struct Compare {
  std::string out;
  RunConfig config;
  HmcOptions hmc;
  CompareOptions options;
  std::string landmarks_source, holdout_source;
};

Result<Compare> ReadCompare(const std::string& out) {
  Compare c;
  c.out = out;
  Result<ConfigNode> root = ConfigNode::ReadFile(out + "/compare.json");
  if (!root.ok()) return root.status();
  GLASS_RETURN_IF_ERROR(ReadWrittenRunConfig(*root, &c.config));
  for (auto [key, read] : std::vector<std::pair<const char*, std::function<Status(ConfigNode&)>>>{
           {"compare", [&](ConfigNode& n) { return ReadConfig(n, &c.options); }},
           {"hmc", [&](ConfigNode& n) { return ReadConfig(n, &c.hmc); }},
           {"split", [&](ConfigNode& n) {
              GLASS_RETURN_IF_ERROR(n.Read("landmarks", &c.landmarks_source));
              return n.Read("holdout", &c.holdout_source);
            }}}) {
    Result<ConfigNode> section = root->Section(key);
    if (!section.ok()) return section.status();
    GLASS_RETURN_IF_ERROR(read(*section));
  }
  GLASS_RETURN_IF_ERROR(root->CheckAllRead());
  GLASS_RETURN_IF_ERROR(c.options.Validate());
  return c;
}

// The metrics of every finished method of the compare in `folder` (those with a metrics.json);
// an unreadable or malformed file is an error.
Result<std::map<CompareMethod, MethodMetrics>> FinishedMetrics(const std::string& folder) {
  std::map<CompareMethod, MethodMetrics> out;
  for (const auto& [n, m] : CompareMethodNames()) {
    const std::string file = folder + "/methods/" + n + "/metrics.json";
    if (!fs::exists(file)) continue;
    Result<ConfigNode> j = ConfigNode::ReadFile(file);
    if (!j.ok()) return j.status();
    GLASS_RETURN_IF_ERROR(out[m].Read(*j));
  }
  return out;
}

// Every VAE's training options: the config's, with this method's energy terms.
TrainOptions TrainFor(const Compare& c, CompareMethod m) {
  TrainOptions t = c.config.train;
  t.threads = c.options.threads;
  const bool deform = m == CompareMethod::kGlass || m == CompareMethod::kDeform ||
                      m == CompareMethod::kDeformPerturb;
  if (!deform) t.sigma = 0.0;
  t.limp_weight = m == CompareMethod::kLimp ? c.options.limp_weight : 0.0;
  return t;
}

class Runner {
 public:
  Runner(Compare c, const CompareCallbacks& cb) : c_(std::move(c)), cb_(cb) {}

  const Comm& comm() const { return cb_.comm ? *cb_.comm : SelfComm(); }
  std::string LogFile(int rank) const {
    return c_.out + (rank == 0 ? "/log.txt" : "/log-rank-" + std::to_string(rank) + ".txt");
  }

  Status Open() {
    const std::string log = LogFile(comm().rank());
    log_.open(log, std::ios::app);
    if (!log_) return IoError(log + ": cannot open for appending");
    Result<Dataset> l = LoadDataset(c_.out + "/landmarks");
    if (!l.ok()) return l.status();
    Result<Dataset> h = LoadDataset(c_.out + "/holdout");
    if (!h.ok()) return h.status();
    landmarks_ = l->poses;
    holdout_ = h->poses;
    F_ = l->F;
    return Status::Ok();
  }

  void Say(const std::string& line) {
    log_ << line << "\n" << std::flush;
    if (cb_.on_message) cb_.on_message(line);
  }
  bool Stopped() const { return cb_.stop && cb_.stop->load(); }

  std::string Dir(CompareMethod m) const { return c_.out + "/methods/" + MethodName(m); }

  // A fresh VAE trained on `poses`; *stopped when the stop flag ended training early.
  Result<ShapeVae> Train(const std::vector<MatrixX3d>& poses, TrainOptions t, bool* stopped) {
    Result<Normalization> norm = FitBoundingBox(poses);
    if (!norm.ok()) return norm.status();
    Result<ShapeVae> model = ShapeVae::Create(c_.config.vae, F_, static_cast<int>(poses[0].rows()),
                                              *norm, t.seed, t.device);
    if (!model.ok()) return model.status();
    Clock::time_point last = Clock::now();
    Result<TrainSummary> s = model->Train(
        poses, t,
        [&](const EpochReport& e) {
          if (e.epoch == 1 || e.epoch == e.epochs || Since(last) > 10.0) {
            last = Clock::now();
            char buf[200];
            std::snprintf(buf, sizeof buf,
                          "    epoch %d/%d  rec %.3e  ARAPReg %.3e  LIMP %.3e  ETA %s", e.epoch,
                          e.epochs, e.reconstruction, e.energy, e.limp,
                          FormatDuration(e.eta_seconds).c_str());
            Say(buf);
          }
          return true;
        },
        "", cb_.stop);
    if (!s.ok()) return s.status();
    *stopped = s->interrupted;
    return model;
  }

  // Runs method m to its metrics; false in *stopped when interrupted.
  Result<MethodMetrics> RunMethod(CompareMethod m, bool* stopped) {
    *stopped = false;
    const std::string dir = Dir(m);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return IoError(dir + ": cannot create folder (" + ec.message() + ")");
    const int target = c_.options.target > 0 ? c_.options.target : c_.config.augment.target;
    const int L = static_cast<int>(landmarks_.size());
    std::vector<MatrixX3d> generated;
    Result<ShapeVae> model = Status(StatusCode::kInvalidArgument, "no model");
    bool sample_model = true;

    if (m == CompareMethod::kLandmarks || m == CompareMethod::kHoldout)  // no model to score
      return EvaluateMethod(m == CompareMethod::kLandmarks ? landmarks_ : holdout_, F_, holdout_,
                            nullptr, landmarks_, c_.options.threads, {}, c_.options.alignment,
                            c_.options.smoothness_scale);
    if (IsAugmentMethod(m)) {
      const std::string run = dir + "/run";
      if (!IsAugmentRun(run)) {
        RunConfig rc = c_.config;
        rc.train = TrainFor(c_, m);
        rc.augment.target = target;
        rc.augment.threads = c_.options.threads;
        rc.augment.project = m != CompareMethod::kPerturb && m != CompareMethod::kDeformPerturb;
        rc.augment.high_res = false;
        Dataset d;
        d.poses = landmarks_;
        d.F = F_;
        for (int i = 0; i < L; ++i) d.files.push_back(c_.out + "/landmarks/" + Id(i) + ".obj");
        GLASS_RETURN_IF_ERROR(CreateAugmentRun(run, d, c_.out + "/landmarks", rc, false));
      }
      AugmentCallbacks acb;
      acb.on_message = [&](const std::string& line) { Say("    " + line); };
      acb.stop = cb_.stop;
      Result<AugmentSummary> s = RunAugmentation(run, acb, c_.options.threads);
      if (!s.ok()) return s.status();
      if (s->interrupted || !s->done) {
        *stopped = true;
        return MethodMetrics{};
      }
      Result<Dataset> shapes = LoadDataset(run + "/shapes");
      if (!shapes.ok()) return shapes.status();
      generated = shapes->poses;
      model = ShapeVae::Load(run + "/model.vae");
      if (!model.ok()) return model.status();
      sample_model = false;
    } else {
      const std::string file = dir + "/model.vae";
      // Deep-MCMC samples the vanilla VAE: the same config and seed, so reuse it when trained.
      const std::string vanilla = Dir(CompareMethod::kVanilla) + "/model.vae";
      if (!fs::exists(file) && m == CompareMethod::kDeepMcmc && fs::exists(vanilla)) {
        std::error_code copy_ec;
        fs::copy_file(vanilla, file, copy_ec);
        if (copy_ec)
          return IoError(file + ": cannot copy the vanilla model (" + copy_ec.message() + ")");
        Say("    the vanilla VAE of this compare, copied");
      }
      if (fs::exists(file)) {
        model = ShapeVae::Load(file);
        if (!model.ok()) return model.status();
      } else {
        TrainOptions t = TrainFor(c_, m);
        std::vector<MatrixX3d> poses = landmarks_;
        if (m == CompareMethod::kInterp || m == CompareMethod::kInterpEnergy ||
            m == CompareMethod::kArapInterp) {
          const ShapeBaseline b = m == CompareMethod::kInterp         ? ShapeBaseline::kInterp
                                  : m == CompareMethod::kInterpEnergy ? ShapeBaseline::kInterpEnergy
                                                                      : ShapeBaseline::kArapInterp;
          const Clock::time_point t0 = Clock::now();
          Result<std::vector<MatrixX3d>> extra = BaselineShapes(b, landmarks_, F_, target - L);
          if (!extra.ok()) return extra.status();
          poses.insert(poses.end(), extra->begin(), extra->end());
          // Anchored like GLASS's trainings on its augmented set, so the models compare alike.
          if (c_.config.augment.anchor_landmarks) t.anchors = L;
          const int per_epoch =
              static_cast<int>(StepsPerEpoch(static_cast<int64_t>(poses.size()), t));
          t.epochs = std::max(1, (c_.options.augmented_steps + per_epoch - 1) / per_epoch);
          Say("    " + std::to_string(extra->size()) + " shapes made in " +
              FormatDuration(Since(t0)) + "; training on " + std::to_string(poses.size()) +
              " shapes for " + std::to_string(t.epochs) + " epochs (" +
              std::to_string(t.epochs * per_epoch) + " steps)");
        } else {
          t.epochs = c_.config.augment.first_epochs;
          Say("    training on the " + std::to_string(L) + " landmarks for " +
              std::to_string(t.epochs) + " epochs (sigma " + std::to_string(t.sigma) +
              (t.limp_weight > 0 ? ", LIMP weight " + std::to_string(t.limp_weight) : "") + ")");
        }
        model = Train(poses, t, stopped);
        if (!model.ok()) return model.status();
        if (*stopped) return MethodMetrics{};
        GLASS_RETURN_IF_ERROR(model->Save(file));
      }
    }

    if (m == CompareMethod::kDeepMcmc) {
      HmcOptions h = c_.hmc;
      h.samples = c_.options.samples;
      Clock::time_point last = Clock::now();
      Result<HmcResult> r = LatentHmc(
          *model, landmarks_, h,
          [&](int done, int total) {
            if (done == total || Since(last) > 10.0) {
              last = Clock::now();
              Say("    HMC transition " + std::to_string(done) + "/" + std::to_string(total));
            }
          },
          cb_.stop);
      if (!r.ok()) return r.status();
      if (r->interrupted) {
        *stopped = true;
        return MethodMetrics{};
      }
      char buf[160];
      std::snprintf(buf, sizeof buf, "    HMC: acceptance %.2f, step %.3g, mean energy %.3e",
                    r->acceptance, r->step_size, r->mean_energy);
      Say(buf);
      generated = model->Decode(r->codes);
    } else if (sample_model) {
      generated = model->Decode(model->SampleCodes(c_.options.samples, 0, c_.options.scale));
    }
    // Deep-MCMC's model is the vanilla VAE: its interpolation is vanilla's (the paper omits it).
    const bool interpolation = m != CompareMethod::kDeepMcmc;
    return EvaluateMethod(generated, F_, holdout_, interpolation ? &*model : nullptr, landmarks_,
                          c_.options.threads, {}, c_.options.alignment,
                          c_.options.smoothness_scale);
  }

  Result<CompareSummary> Run() {
    const Clock::time_point t0 = Clock::now();
    Result<std::vector<CompareMethod>> methods = ParseCompareMethods(c_.options.methods);
    if (!methods.ok()) return methods.status();
    CompareSummary summary;
    summary.methods = static_cast<int>(methods->size());
    const int rank = comm().rank(), ranks = comm().size();
    // Which methods are unfinished is rank 0's view, taken before any rank starts one (a fast
    // method finished by one rank must not shift another rank's share).
    std::string finished;
    for (CompareMethod m : *methods) finished += fs::exists(Dir(m) + "/metrics.json") ? '1' : '0';
    GLASS_RETURN_IF_ERROR(comm().Broadcast(&finished));
    if (finished.size() != methods->size()) return IoError("a bad message from rank 0");
    int k = 0, unfinished = 0;
    Status status;
    for (CompareMethod m : *methods) {
      ++k;
      const std::string metrics = Dir(m) + "/metrics.json";
      const std::string tag = (ranks > 1 ? "rank " + std::to_string(rank) + ": " : "") + "[" +
                              std::to_string(k) + "/" + std::to_string(summary.methods) + "] " +
                              MethodName(m);
      if (finished[k - 1] == '1') {
        ++summary.done;
        continue;
      }
      if (unfinished++ % ranks != rank) continue;  // another rank's method
      if (Stopped()) {
        summary.interrupted = true;
        break;
      }
      Say(tag + " (" + Heading(m) + "), " + FormatDuration(Since(t0)) + " into this invocation");
      const Clock::time_point tm = Clock::now();
      bool stopped = false;
      Result<MethodMetrics> r = RunMethod(m, &stopped);
      if (!r.ok()) {
        status = Status(r.status().code(), MethodName(m) + ": " + r.status().message());
        break;
      }
      if (stopped) {
        Say(tag + ": stopped; resume with glass compare --out " + c_.out + " --resume");
        summary.interrupted = true;
        break;
      }
      ConfigNode json;
      json.Write("method", MethodName(m));
      json.Write("seconds", Since(tm));
      r->Write(&json);
      if (!(status = WriteFileAtomic(metrics, json.Dump() + "\n")).ok()) break;
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s done in %s: coverage %.4g, smoothness %.4g", tag.c_str(),
                    FormatDuration(Since(tm)).c_str(), r->coverage, r->generation_smoothness);
      std::string line = buf;
      if (r->has_interpolation) {
        std::snprintf(buf, sizeof buf, ", interpolation smoothness %.4g ARAP %.3e frame std %.3e",
                      r->interpolation.smoothness, r->interpolation.arap,
                      r->interpolation.frame_std);
        line += buf;
      }
      Say(line);
      ++summary.done;
    }
    if (ranks > 1) {
      // Every rank's outcome at rank 0; the wait may be as long as the longest method, so it
      // counts as progress while any rank's log keeps growing.
      ByteWriter w;
      w.PutStatus(status);
      w.Put<char>(summary.interrupted);
      std::vector<std::string> all;
      GLASS_RETURN_IF_ERROR(comm().Gather(w.Take(), &all, [&] { return IdleSeconds(); }));
      if (rank != 0) {
        GLASS_RETURN_IF_ERROR(status);
        return summary;
      }
      for (int q = 0; q < ranks; ++q) {
        ByteReader in(all[q]);
        Status theirs;
        char interrupted = 0;
        if (!in.GetStatus(&theirs) || !in.Get(&interrupted))
          return IoError("a bad message from rank " + std::to_string(q));
        if (!theirs.ok() && status.ok())
          status = Status(theirs.code(), "rank " + std::to_string(q) + ": " + theirs.message());
        summary.interrupted = summary.interrupted || interrupted;
      }
      // Finished methods, recounted from the folder (each rank saw only its own finish).
      summary.done = 0;
      for (CompareMethod m : *methods) summary.done += fs::exists(Dir(m) + "/metrics.json");
    }
    GLASS_RETURN_IF_ERROR(status);
    GLASS_RETURN_IF_ERROR(WriteReports(*methods));
    summary.seconds = Since(t0);
    return summary;
  }

  // Seconds since any rank's log last grew (their progress lines come every few seconds).
  double IdleSeconds() const {
    double idle = 1e30;
    for (int q = 0; q < comm().size(); ++q) {
      std::error_code ec;
      const auto t = fs::last_write_time(LogFile(q), ec);
      if (ec) continue;
      idle = std::min(idle,
                      std::chrono::duration<double>(fs::file_time_type::clock::now() - t).count());
    }
    return idle;
  }

  Status WriteReports(const std::vector<CompareMethod>& methods) {
    Result<std::string> tables = CompareTables({c_.out});
    if (!tables.ok()) return tables.status();
    GLASS_RETURN_IF_ERROR(WriteFileAtomic(c_.out + "/tables.md", *tables));
    // metrics.csv: raw values and ratios to vanilla.
    Result<std::map<CompareMethod, MethodMetrics>> finished = FinishedMetrics(c_.out);
    if (!finished.ok()) return finished.status();
    std::map<CompareMethod, MethodMetrics> got;
    for (CompareMethod m : methods)
      if (finished->count(m)) got[m] = finished->at(m);
    auto values = [](const MethodMetrics& m) {
      return std::vector<double>{
          m.coverage,           m.generation_smoothness,   m.interpolation.smoothness,
          m.interpolation.arap, m.interpolation.frame_std, m.extrapolation.smoothness,
          m.extrapolation.arap, m.extrapolation.frame_std};
    };
    const char* cols[] = {"coverage",    "generation_smoothness", "interp_smoothness",
                          "interp_arap", "interp_frame_std",      "extrap_smoothness",
                          "extrap_arap", "extrap_frame_std"};
    std::string csv = "method,generated";
    for (const char* c : cols) csv += std::string(",") + c;
    for (const char* c : cols) csv += std::string(",") + c + "_vs_vanilla";
    csv += "\n";
    const auto van = got.find(CompareMethod::kVanilla);
    for (const auto& [m, mm] : got) {
      csv += MethodName(m) + "," + std::to_string(mm.generated);
      const std::vector<double> v = values(mm);
      const bool interp = mm.has_interpolation;
      char buf[40];
      for (size_t i = 0; i < v.size(); ++i) {
        std::snprintf(buf, sizeof buf, ",%.10g", v[i]);
        csv += (i < 2 || interp) ? buf : ",";
      }
      for (size_t i = 0; i < v.size(); ++i) {
        const bool ok = van != got.end() && (i < 2 || (interp && van->second.has_interpolation));
        const double base = ok ? values(van->second)[i] : 0.0;
        std::snprintf(buf, sizeof buf, ",%.4g", base > 0 ? v[i] / base : 0.0);
        csv += ok && base > 0 ? buf : ",";
      }
      csv += "\n";
    }
    return WriteFileAtomic(c_.out + "/metrics.csv", csv);
  }

 private:
  Compare c_;
  CompareCallbacks cb_;
  std::ofstream log_;
  std::vector<MatrixX3d> landmarks_, holdout_;
  MatrixX3i F_;
};

}  // namespace

const EnumNames<CompareMethod>& CompareMethodNames() {
  static const EnumNames<CompareMethod> names = {
      {"landmarks", CompareMethod::kLandmarks},
      {"holdout", CompareMethod::kHoldout},
      {"vanilla", CompareMethod::kVanilla},
      {"interp", CompareMethod::kInterp},
      {"interp-energy", CompareMethod::kInterpEnergy},
      {"limp", CompareMethod::kLimp},
      {"deep-mcmc", CompareMethod::kDeepMcmc},
      {"arap-interp", CompareMethod::kArapInterp},
      {"glass", CompareMethod::kGlass},
      {"deform", CompareMethod::kDeform},
      {"perturb", CompareMethod::kPerturb},
      {"deform-perturb", CompareMethod::kDeformPerturb},
      {"perturb-project", CompareMethod::kPerturbProject}};
  return names;
}

Result<std::vector<CompareMethod>> ParseCompareMethods(const std::string& list) {
  std::vector<CompareMethod> out;
  if (list.empty()) {
    for (const auto& [n, e] : CompareMethodNames()) out.push_back(e);
    return out;
  }
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    CompareMethod m;
    std::string valid;
    if (!FindEnum(item, CompareMethodNames(), &m, &valid))
      return InvalidArgument("method '" + item + "' is not one of " + valid);
    if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
  }
  if (out.empty()) return InvalidArgument("no methods named in '" + list + "'");
  return out;
}

Status CompareOptions::Validate() const {
  if (vertices < 3) return InvalidArgument("compare.vertices must be >= 3");
  if (target < 0) return InvalidArgument("compare.target must be >= 0");
  if (augmented_steps < 1) return InvalidArgument("compare.augmented_steps must be >= 1");
  if (!(limp_weight > 0)) return InvalidArgument("compare.limp_weight must be > 0");
  if (samples < 1) return InvalidArgument("compare.samples must be >= 1");
  if (!(scale > 0)) return InvalidArgument("compare.scale must be > 0");
  GLASS_RETURN_IF_ERROR(CheckThreadCount("compare.threads", threads));
  return ParseCompareMethods(methods).status();
}

const FolderKind& CompareKind() {
  // Every method's folder holds its model and metrics, and GLASS-like methods an augment run.
  static const FolderKind kind = [] {
    FolderKind k{
        "glass compare 1",
        "a glass compare folder",
        {R"(compare\.json|log\.txt|map\.txt|tables\.md|metrics\.csv)",
         R"((landmarks|holdout)/\d{6,}\.obj)", R"(methods/[a-z-]+/(model\.vae|metrics\.json))",
         R"(methods/[a-z-]+/run/glass-folder)"},
        {R"(landmarks|holdout|methods|methods/[a-z-]+|methods/[a-z-]+/run)"}};
    for (const std::string& f : AugmentRunKind().files)
      k.files.push_back("methods/[a-z-]+/run/(" + f + ")");
    for (const std::string& f : AugmentRunKind().folders)
      k.folders.push_back("methods/[a-z-]+/run/(" + f + ")");
    return k;
  }();
  return kind;
}

bool IsCompare(const std::string& out) { return IsOwnedFolder(out, CompareKind()); }

Status CreateCompare(const std::string& out, const Dataset& landmarks,
                     const std::string& landmarks_source, const Dataset& holdout,
                     const std::string& holdout_source, const RunConfig& config_in,
                     const HmcOptions& hmc, const CompareOptions& options_in, bool force) {
  CompareOptions options = options_in;
  GLASS_RETURN_IF_ERROR(options.Validate());
  RunConfig config = config_in;
  GLASS_RETURN_IF_ERROR(config.train.Validate());
  GLASS_RETURN_IF_ERROR(config.augment.Validate());
  HmcOptions h = hmc;
  h.samples = options.samples;
  GLASS_RETURN_IF_ERROR(h.Validate());
  if (landmarks.num_poses() < 2)
    return InvalidArgument(landmarks_source + ": a comparison needs at least two landmarks");
  if (holdout.num_poses() < 1) return InvalidArgument(holdout_source + ": the holdout is empty");
  if (Status same = CheckSameTopology(holdout.mesh(0), holdout_source, landmarks.F,
                                      landmarks.num_vertices(), landmarks_source);
      !same.ok())
    return InvalidArgument(holdout_source + " and " + landmarks_source +
                           " are not one mesh: " + same.message());
  const int target = options.target > 0 ? options.target : config.augment.target;
  if (target <= landmarks.num_poses())
    return InvalidArgument("compare target " + std::to_string(target) +
                           " must exceed the landmark count " +
                           std::to_string(landmarks.num_poses()));
  if (options.name.empty()) {
    const fs::path p(landmarks_source);
    options.name = (fs::is_directory(p) ? p.filename() : p.stem()).string();
    if (options.name.empty()) options.name = p.parent_path().filename().string();  // "dir/"
  }
  if (options.name.empty()) options.name = landmarks_source;

  // The models' samples are decoded in memory at the working resolution.
  GLASS_RETURN_IF_ERROR(CheckShapeSetFits("compare.samples", options.samples,
                                          std::min(landmarks.num_vertices(), options.vertices)));
  // Before the decimation: a folder that may not be replaced is an error at once.
  GLASS_RETURN_IF_ERROR(CheckCreatable(out, CompareKind(), force));
  // Working resolution.
  std::vector<MatrixX3d> low = landmarks.poses, held = holdout.poses;
  MatrixX3i F = landmarks.F;
  std::vector<int> map;
  if (landmarks.num_vertices() > options.vertices) {
    DecimationOptions d;
    d.target_vertices = options.vertices;
    Result<Decimation> dec = DecimateKeepingVertices(landmarks.mesh(0), d);
    if (!dec.ok())
      return Status(dec.status().code(), landmarks_source + ": cannot decimate to " +
                                             std::to_string(options.vertices) +
                                             " vertices: " + dec.status().message());
    F = dec->low.F;
    map = dec->to_original;
    for (MatrixX3d& P : low) P = RestrictToSubset(P, map);
    for (MatrixX3d& P : held) P = RestrictToSubset(P, map);
  }
  config.vae.num_vertices = static_cast<int>(low[0].rows());
  GLASS_RETURN_IF_ERROR(config.vae.Validate());

  // Built in a staging folder and renamed: a complete new compare or nothing.
  return CreateOwnedFolder(out, CompareKind(), force, [&](const std::string& tmp) -> Status {
    std::error_code ec;
    GLASS_RETURN_IF_ERROR(WriteSet(tmp + "/landmarks", low, F));
    GLASS_RETURN_IF_ERROR(WriteSet(tmp + "/holdout", held, F));
    if (!map.empty()) GLASS_RETURN_IF_ERROR(WriteIndexMap(tmp + "/map.txt", map));
    fs::create_directories(tmp + "/methods", ec);
    if (ec) return IoError(tmp + "/methods: cannot create folder (" + ec.message() + ")");
    ConfigNode root, compare, hmc_node, split;
    WriteRunConfig(config, &root);
    WriteConfig(options, &compare);
    WriteConfig(h, &hmc_node);
    split.Write("landmarks", landmarks_source);
    split.Write("holdout", holdout_source);
    root.SetSection("compare", compare);
    root.SetSection("hmc", hmc_node);
    root.SetSection("split", split);
    GLASS_RETURN_IF_ERROR(WriteFileAtomic(tmp + "/log.txt", ""));
    return WriteFileAtomic(tmp + "/compare.json", root.Dump() + "\n");
  });
}

namespace {

// Whether every rank sees rank 0's `out` (a shared filesystem): rank 0 creates a marker file of
// its own there, every rank looks for it, rank 0 removes it. The verdict is every rank's.
Status CheckSharedFolder(const Comm& comm, const std::string& out) {
  std::string marker = out + "/.glass-mpi-check-" + std::to_string(::getpid());
  if (comm.is_root() && !std::ofstream(marker)) marker.clear();  // told to every rank below
  GLASS_RETURN_IF_ERROR(comm.Broadcast(&marker));
  if (marker.empty()) return IoError(out + ": rank 0 cannot create a file there");
  std::vector<std::string> seen;
  GLASS_RETURN_IF_ERROR(comm.Gather(fs::exists(marker) ? "1" : "0", &seen));
  std::string verdict;
  if (comm.is_root()) {
    std::error_code ec;
    fs::remove(marker, ec);
    for (size_t q = 0; q < seen.size(); ++q)
      if (seen[q] != "1")
        verdict = "rank " + std::to_string(q) + " does not see " + out +
                  ": glass compare under MPI needs the folder on a filesystem every rank shares";
  }
  GLASS_RETURN_IF_ERROR(comm.Broadcast(&verdict));
  return verdict.empty() ? Status::Ok() : IoError(verdict);
}

}  // namespace

Result<CompareSummary> RunCompare(const std::string& out, const CompareCallbacks& callbacks) {
  const Comm& comm = callbacks.comm ? *callbacks.comm : SelfComm();
  if (comm.size() > 1) GLASS_RETURN_IF_ERROR(CheckSharedFolder(comm, out));
  if (!IsCompare(out)) return InvalidArgument(out + " holds no glass compare");
  Result<Compare> c = ReadCompare(out);
  if (!c.ok()) return c.status();
  // One job at a time on the folder: rank 0 holds the lock for all of its ranks.
  Result<FolderLock> lock = Status(StatusCode::kInvalidArgument, "not rank 0");
  Status ready;
  if (comm.is_root()) {
    lock = FolderLock::Acquire(out, CompareKind());
    if (!lock.ok()) ready = lock.status();
  }
  Runner runner(*c, callbacks);
  if (ready.ok()) ready = runner.Open();
  if (comm.size() > 1) {  // every rank starts, or none does
    std::vector<std::string> all;
    GLASS_RETURN_IF_ERROR(comm.AllGather(ready.ok() ? "" : ready.message(), &all));
    for (size_t q = 0; q < all.size() && ready.ok(); ++q)
      if (!all[q].empty()) ready = IoError("rank " + std::to_string(q) + ": " + all[q]);
  }
  GLASS_RETURN_IF_ERROR(ready);
  return runner.Run();
}

namespace {

// One split's metrics by method (only the finished ones).
struct Split {
  std::string name;
  std::map<CompareMethod, MethodMetrics> metrics;
};

std::string Ratio(double v, double base) {
  if (!(base > 0) || !std::isfinite(v)) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v / base);
  return buf;
}

}  // namespace

Result<std::string> CompareTables(const std::vector<std::string>& folders) {
  std::vector<Split> splits;
  for (const std::string& f : folders) {
    Result<Compare> c = ReadCompare(f);
    if (!c.ok()) return c.status();
    Result<std::map<CompareMethod, MethodMetrics>> metrics = FinishedMetrics(f);
    if (!metrics.ok()) return metrics.status();
    splits.push_back(
        {c->options.name + (c->options.alignment == Alignment::kRigid ? " (rigidly aligned)" : "") +
             (c->options.smoothness_scale == SmoothnessScale::kArea ? " (smoothness at unit area)"
                                                                    : ""),
         *metrics});
  }
  using M = CompareMethod;
  // One table: for each split a row of cells, each cell the listed quantities ÷ vanilla's.
  using Getter = std::function<double(const MethodMetrics&)>;
  auto table = [&](const std::string& title, const std::vector<M>& cols,
                   const std::vector<Getter>& quantities, bool needs_interpolation) {
    std::string t = "### " + title + "\n\n| Data |";
    for (M m : cols) t += " " + Heading(m) + " |";
    t += "\n|---|";
    for (size_t i = 0; i < cols.size(); ++i) t += "---|";
    t += "\n";
    for (const Split& s : splits) {
      t += "| " + s.name + " |";
      const auto van = s.metrics.find(M::kVanilla);
      for (M m : cols) {
        const auto it = s.metrics.find(m);
        std::string cell;
        for (size_t q = 0; q < quantities.size(); ++q) {
          std::string v = "—";
          if (it != s.metrics.end() && van != s.metrics.end() &&
              (!needs_interpolation ||
               (it->second.has_interpolation && van->second.has_interpolation)))
            v = Ratio(quantities[q](it->second), quantities[q](van->second));
          cell += (q ? " / " : "") + v;
        }
        t += " " + cell + " |";
      }
      t += "\n";
    }
    return t + "\n";
  };
  const Getter gen_smooth = [](const MethodMetrics& m) { return m.generation_smoothness; };
  const Getter coverage = [](const MethodMetrics& m) { return m.coverage; };
  const Getter i_smooth = [](const MethodMetrics& m) { return m.interpolation.smoothness; };
  const Getter i_arap = [](const MethodMetrics& m) { return m.interpolation.arap; };
  const Getter i_std = [](const MethodMetrics& m) { return m.interpolation.frame_std; };
  const Getter e_smooth = [](const MethodMetrics& m) { return m.extrapolation.smoothness; };
  std::string md;
  md += table(
      "Generation (Table 1): mesh smoothness / coverage of the holdout, ÷ Vanilla VAE, lower is "
      "better",
      {M::kVanilla, M::kLandmarks, M::kHoldout, M::kInterp, M::kInterpEnergy, M::kLimp,
       M::kDeepMcmc, M::kArapInterp, M::kGlass},
      {gen_smooth, coverage}, false);
  md += table(
      "Interpolation (Table 2): smoothness / ARAP / inter-frame std, ÷ Vanilla VAE, lower is "
      "better",
      {M::kVanilla, M::kInterp, M::kInterpEnergy, M::kLimp, M::kArapInterp, M::kGlass},
      {i_smooth, i_arap, i_std}, true);
  md += table("Extrapolation (supplement): mesh smoothness, ÷ Vanilla VAE, lower is better",
              {M::kVanilla, M::kInterp, M::kInterpEnergy, M::kLimp, M::kArapInterp, M::kGlass},
              {e_smooth}, true);
  md += table(
      "Ablations: interpolation smoothness / ARAP / inter-frame std (and, below, generation "
      "smoothness / coverage), ÷ (1) Vanilla VAE",
      {M::kVanilla, M::kDeform, M::kPerturb, M::kDeformPerturb, M::kPerturbProject, M::kGlass},
      {i_smooth, i_arap, i_std}, true);
  md += table("Ablations: generation smoothness / coverage, ÷ (1) Vanilla VAE",
              {M::kVanilla, M::kLandmarks, M::kHoldout, M::kDeform, M::kPerturb, M::kDeformPerturb,
               M::kPerturbProject, M::kGlass},
              {gen_smooth, coverage}, false);
  // Raw values, for the record.
  md +=
      "### Raw values (coverage, generation smoothness, interpolation ARAP)\n\n| Data | method "
      "| generated | coverage | gen. smoothness | interp. smoothness | interp. ARAP | interp. "
      "frame std |\n|---|---|---|---|---|---|---|---|\n";
  for (const Split& s : splits)
    for (const auto& [m, mm] : s.metrics) {
      char buf[256];
      if (mm.has_interpolation)
        std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.4g | %.4g | %.4g | %.3e | %.3e |\n",
                      s.name.c_str(), Heading(m).c_str(), mm.generated, mm.coverage,
                      mm.generation_smoothness, mm.interpolation.smoothness, mm.interpolation.arap,
                      mm.interpolation.frame_std);
      else
        std::snprintf(buf, sizeof buf, "| %s | %s | %d | %.4g | %.4g | — | — | — |\n",
                      s.name.c_str(), Heading(m).c_str(), mm.generated, mm.coverage,
                      mm.generation_smoothness);
      md += buf;
    }
  return md;
}

}  // namespace glass
