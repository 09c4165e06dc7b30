#include "augment/run.h"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "augment/explore.h"
#include "augment/orientation.h"
#include "augment/run_folder.h"
#include "augment/symmetry.h"
#include "common/format.h"
#include "eval/metrics.h"
#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "io/normalization.h"
#include "io/npz.h"
#include "io/text_arrays.h"
#include "resolution/decimate.h"
#include "resolution/transfer.h"
#include "solvers/geometry.h"
#include "vae/shape_vae.h"

namespace glass {

namespace fs = std::filesystem;

namespace {

// Seeds per round whose numerical failure (not an energy rejection) the log spells out.
constexpr int kFailuresShown = 3;

// The run's inputs, section "run" of config.json.
struct RunInfo {
  std::string source;      // the data the landmarks came from
  int landmarks = 0;       // L: shapes 0..L−1
  int input_vertices = 0;  // vertices of the input poses
  int vertices = 0;        // working resolution
  bool decimated = false;  // map.txt and landmarks-highres/ exist

  template <class V>
  void VisitFields(V& v) {
    v.Field("source", source, "data the landmarks came from");
    v.Field("landmarks", landmarks, "landmark count");
    v.Field("input_vertices", input_vertices, "vertices of the input");
    v.Field("vertices", vertices, "working vertices");
    v.Field("decimated", decimated, "input decimated to the working resolution");
  }
};

// Reads the folder's config.json (sections vae, train, augment, run; every key validated) and
// state.json; returns config.json's root for rewriting.
Result<ConfigNode> ReadRunFolder(const RunFolder& folder, RunConfig* config, RunInfo* info,
                                 RunState* state) {
  Result<ConfigNode> root = ConfigNode::ReadFile(folder.config());
  if (!root.ok()) return root.status();
  GLASS_RETURN_IF_ERROR(ReadWrittenRunConfig(*root, config));
  Result<ConfigNode> run = root->Section("run");
  if (!run.ok()) return run.status();
  GLASS_RETURN_IF_ERROR(ReadConfig(*run, info));
  GLASS_RETURN_IF_ERROR(root->CheckAllRead());
  if (info->landmarks < 1 || info->vertices < 1)
    return ParseError(folder.config() + ": run.landmarks and run.vertices must be positive");
  Result<RunState> st = folder.ReadState();
  if (!st.ok()) return st.status();
  *state = *st;
  return root;
}

// The MPI job's protocol (issue 18). Rank 0 runs the run as a single process would and, before
// each training or exploration, broadcasts an order; the other ranks (workers) hold a copy of the
// set and the model from the orders and never touch the folder.
enum class OrderKind : int32_t { kStop = 0, kTrain = 1, kExplore = 2 };

// The round's seeds (the set's first `round_start` shapes) and their MMR set in the model's space.
struct RoundSeeds {
  std::vector<MatrixX3d> seeds;
  CosineSet set;
};
RoundSeeds MakeRoundSeeds(const ShapeVae& vae, const std::vector<MatrixX3d>& shapes,
                          int round_start) {
  RoundSeeds r{{shapes.begin(), shapes.begin() + round_start},
               CosineSet(static_cast<int>(shapes[0].rows()))};
  for (const MatrixX3d& W : r.seeds) r.set.Add(vae.normalization().Apply(W));
  return r;
}

// Seed i of `round` (its generator seeded by the run seed, the round and i). An exception (a bug
// or an allocation failure) becomes *error instead.
SeedResult ExploreSeedOf(const ShapeVae& vae, const RoundSeeds& round_seeds,
                         const AugmentOptions& options, int round, int i, std::string* error) {
  try {
    return ExploreSeed(vae, round_seeds.seeds[i], round_seeds.set, options,
                       MixSeed(static_cast<uint64_t>(options.seed), round, i));
  } catch (const std::exception& e) {
    *error = dynamic_cast<const std::bad_alloc*>(&e) ? std::string("out of memory")
                                                     : std::string(e.what());
    return SeedResult();
  }
}

// The threads of an invocation: the flag (≥ 0) or the config's augment.threads, 0 meaning the
// cores this rank may use.
int ResolveThreads(int flag, int config) {
  const int t = flag >= 0 ? flag : config;
  return t > 0 ? t : CoresPerRank();
}

// Explores the round's positions p in [begin, begin + #seeds) with p ≡ rank (mod ranks), seeds[k]
// the seed at position begin + k, on `threads` threads, as (p, ok, result or error message)
// records in position order.
std::string ExploreBlock(const ShapeVae& vae, const RoundSeeds& round_seeds,
                         const AugmentOptions& options, int round, const std::vector<int>& seeds,
                         int begin, int rank, int ranks, int threads) {
  std::vector<int> positions;
  for (int k = 0; k < static_cast<int>(seeds.size()); ++k)
    if ((begin + k) % ranks == rank) positions.push_back(begin + k);
  std::vector<SeedResult> results(positions.size());
  std::vector<std::string> errors(positions.size());
  std::atomic<size_t> next{0};
  auto work = [&] {
    const ScopedThreads one(1);  // torch, OpenMP: each worker on its own thread only
    for (size_t k; (k = next++) < positions.size();)
      results[k] =
          ExploreSeedOf(vae, round_seeds, options, round, seeds[positions[k] - begin], &errors[k]);
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < std::min<int>(threads, static_cast<int>(positions.size())); ++w)
    pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  ByteWriter out;
  for (size_t k = 0; k < positions.size(); ++k) {
    out.Put<int32_t>(positions[k]);
    out.Put<char>(errors[k].empty());
    if (errors[k].empty())
      WriteSeedResult(results[k], &out);
    else
      out.PutString(errors[k]);
  }
  return out.Take();
}

// Rank 0's side of the workers: every exit of the run releases them once (a stop order).
struct Workers {
  const Comm* comm = &SelfComm();
  bool released = false;
  bool any() const { return comm->size() > 1; }
  // Aborts the job when the message cannot be sent: the workers would wait for it.
  void Send(const std::string& order) const {
    std::string bytes = order;
    const Status s = comm->Broadcast(&bytes);
    if (!s.ok()) comm->Abort("rank 0 cannot send its order: " + s.message(), 1);
  }
  void Release() {
    if (!any() || released) return;
    released = true;
    ByteWriter w;
    w.Put(OrderKind::kStop);
    Send(w.Take());
  }
};

struct Runner {
  explicit Runner(const std::string& dir) : folder(dir), out(folder.dir()) {}
  Workers* workers = nullptr;  // the MPI job's other ranks (none: a single process)
  int synced = 0;              // shapes the workers hold (the set's first ones)
  RunFolder folder;
  std::string out;
  RunConfig config;
  RunInfo info;
  RunState state;
  AugmentCallbacks cb;
  int threads = 1;
  MatrixX3i F;
  std::vector<MatrixX3d> shapes;  // the set, id order, as written to shapes/
  // augment.orientations = output: the loop's copy of every shape (as projected, loop-shapes/);
  // empty otherwise, the loop then works on `shapes` itself.
  std::vector<MatrixX3d> loop;
  std::vector<int> root;         // root landmark of each shape
  std::vector<int> shape_round;  // the round that added each shape (landmarks: 0)
  // NormalizeEach of the set's first shapes, for augment.orientations landmarks / output and
  // selection farthest (built on first use, then one pose per commit).
  std::vector<MatrixX3d> normalized;
  RunAppender log;
  Clock::time_point start = Clock::now();
  AugmentSummary summary;
  // Measured in this invocation, for the run's ETA (0 = not yet measured).
  double seconds_per_step = 0, seconds_per_seed = 0;

  // Adam steps a training round on n shapes runs (the epoch cap applied).
  int64_t RoundSteps(int round, int n, bool final_round = false) const {
    const int per_epoch = static_cast<int>(StepsPerEpoch(n, RoundTrain(round)));
    return static_cast<int64_t>(RoundEpochs(round, per_epoch, final_round)) * per_epoch;
  }
  // The training options of round r (before its epoch count): anchors after round 0.
  TrainOptions RoundTrain(int round) const {
    TrainOptions t = config.train;
    t.anchors = config.augment.anchor_landmarks && round > 0 ? info.landmarks : 0;
    return t;
  }
  int ModelRound(int r) const { return config.augment.ModelRound(r); }
  bool FirstPass(int r) const { return config.augment.FirstPass(r); }
  bool TrainsAfter(int r) const { return config.augment.TrainsAfter(r); }
  // The first seed of round r: 0 for a whole-set round, else the first shape round r − 1 added
  // (round_start when it added none: the round has no seeds).
  int SeedBegin(int r, int round_start) const {
    if (FirstPass(r)) return 0;
    int i = round_start;
    while (i > 0 && shape_round[i - 1] == r - 1) --i;
    return i;
  }
  // Epochs (at most) of round r's training with per_epoch steps each: round 0 first_epochs; later
  // rounds train.epochs capped at max_round_steps; the final one final_epochs, uncapped.
  int RoundEpochs(int round, int per_epoch, bool final_round) const {
    const AugmentOptions& a = config.augment;
    if (final_round) return a.final_epochs > 0 ? a.final_epochs : config.train.epochs;
    if (round == 0) return a.first_epochs;
    int epochs = config.train.epochs;
    if (a.max_round_steps > 0)
      epochs = std::max(1, std::min(epochs, a.max_round_steps / per_epoch));
    return epochs;
  }
  // Seconds from the end of round r (its training included) with n shapes, `added` of them by
  // round r, to the end of the run, if every seed is accepted (rejections and early stopping move
  // it either way); < 0 until both rates were measured in this invocation.
  double AfterTraining(int r, int n, int added) const {
    if (seconds_per_step <= 0 || seconds_per_seed <= 0) return -1;
    const int target = config.augment.target, max_rounds = config.augment.max_rounds;
    double t = 0;
    while (n < target && r < max_rounds) {
      ++r;
      added = std::min(FirstPass(r) ? n : added, target - n);
      t += seconds_per_seed * added;
      n += added;
      if (n >= target || r >= max_rounds) break;
      if (TrainsAfter(r)) t += seconds_per_step * RoundSteps(r, n);
    }
    if (config.augment.final_training) t += seconds_per_step * RoundSteps(r, n, true);
    return t;
  }
  // "  ETA run …" for a line, or "" when unknown.
  static std::string EtaRun(double seconds) {
    return seconds < 0 ? "" : "  ETA run " + FormatDuration(seconds);
  }

  int count() const { return static_cast<int>(shapes.size()); }
  bool TurnsOutputOnly() const { return config.augment.orientations == OrientationMode::kOutput; }
  // The shapes the VAE trains on, exploration starts from and the codes encode.
  const std::vector<MatrixX3d>& Loop() const { return TurnsOutputOnly() ? loop : shapes; }
  bool Stopped() const { return cb.stop && cb.stop->load(); }

  void Say(const std::string& line) {
    if (cb.on_message) cb.on_message(line);
    (void)log.Append(line);  // the log is a convenience: a failed write must not stop the run
  }

  Status SetState(const RunState& s) {
    state = s;
    return folder.WriteState(state);
  }
  std::string Phase() const { return EnumName(state.phase, RunPhaseNames()); }

  bool Distributed() const { return workers && workers->any(); }
  // Broadcasts an order: the run's config, round, the shapes the workers lack, the model, and for
  // a training its options.
  Status SendOrder(OrderKind kind, const ShapeVae& vae, const TrainOptions* train) {
    ByteWriter w;
    w.Put(kind);
    ConfigNode root;
    WriteRunConfig(config, &root);
    w.PutString(root.Dump());
    w.Put<int32_t>(state.round);
    w.Put<int32_t>(state.round_start);
    w.Put<int32_t>(synced);
    w.Put<int32_t>(count() - synced);
    if (synced == 0) w.PutMatrix(F);
    for (int id = synced; id < count(); ++id) w.PutMatrix(Loop()[id]);
    Result<std::string> model = vae.ToBytes();
    if (!model.ok()) return model.status();
    w.PutString(*model);
    if (train) {
      ConfigNode t;
      WriteConfig(*train, &t);
      w.PutString(t.Dump());
    }
    workers->Send(w.Take());
    synced = count();
    return Status::Ok();
  }

  Status Load();
  Status TrainPhase(bool final_round);
  Status ExplorePhase();
  Status FinalPhase();
  Result<ShapeVae> LoadCheckpoint(int round) const {
    return ShapeVae::Load(folder.checkpoint(round), config.train.device);
  }
};

Status Runner::Load() {
  GLASS_RETURN_IF_ERROR(ReadRunFolder(folder, &config, &info, &state).status());
  GLASS_RETURN_IF_ERROR(log.Open(folder.log()));

  // The set: the manifest's shapes once round 0 wrote the landmark lines, else the landmarks.
  Result<std::vector<ManifestRow>> rows =
      folder.ReadManifest(config.augment.eigen_directions, static_cast<int>(config.vae.latent_dim));
  if (!rows.ok()) return rows.status();
  const int listed = static_cast<int>(rows->size());
  if (listed > 0 && listed < info.landmarks)
    return ParseError(folder.manifest() + ": lists " + std::to_string(listed) +
                      " shapes, fewer than the " + std::to_string(info.landmarks) + " landmarks");
  const int n = std::max(listed, info.landmarks);
  for (int id = 0; id < n; ++id) {
    const std::string file = folder.shape(id);
    Result<Mesh> m = ReadMesh(file);
    if (!m.ok()) return Status(m.status().code(), m.status().message() + " (listed in manifest)");
    if (id == 0) F = m->F;
    GLASS_RETURN_IF_ERROR(CheckSameTopology(
        *m, file, F, shapes.empty() ? m->V.rows() : shapes[0].rows(), folder.shape(0)));
    if (TurnsOutputOnly()) {
      if (id < info.landmarks) {
        loop.push_back(m->V);
      } else {
        const std::string loop_file = folder.loop_shape(id);
        Result<Mesh> l = ReadMesh(loop_file);
        if (!l.ok())
          return Status(l.status().code(), l.status().message() + " (the loop's copy of shape " +
                                               std::to_string(id) + ", listed in manifest)");
        GLASS_RETURN_IF_ERROR(CheckSameTopology(*l, loop_file, F, shapes[0].rows(), file));
        loop.push_back(std::move(l->V));
      }
    }
    shapes.push_back(std::move(m->V));
    root.push_back(id < listed ? (*rows)[id].root : id);
    shape_round.push_back(id < listed ? (*rows)[id].round : 0);
  }
  summary.landmarks = info.landmarks;
  return Status::Ok();
}

Status Runner::TrainPhase(bool final_round) {
  const int r = state.round;
  Result<ShapeVae> vae = Status(StatusCode::kInvalidArgument, "");
  if (r == 0) {
    Result<Normalization> norm = FitBoundingBox(shapes);
    if (!norm.ok()) return norm.status();
    vae = ShapeVae::Create(config.vae, F, shapes[0].rows(), *norm,
                           static_cast<int64_t>(MixSeed(config.augment.seed, 0xC0DE) >> 2),
                           config.train.device);
  } else {
    vae = LoadCheckpoint(ModelRound(r));
  }
  if (!vae.ok()) return vae.status();
  TrainOptions t = RoundTrain(r);
  t.seed = static_cast<int64_t>(MixSeed(config.augment.seed, r, 1) >> 2);
  t.threads = threads;
  const int steps_per_epoch = static_cast<int>(StepsPerEpoch(count(), t));
  t.epochs = RoundEpochs(r, steps_per_epoch, final_round);
  if (final_round) {
    t.patience = config.augment.final_patience;
    if (config.augment.final_until_landmarks) {
      t.plateau_decay = config.augment.final_plateau_decay;
      t.anchor_boost = config.augment.final_landmark_boost;
    }
  }
  Say("round " + std::to_string(r) + (final_round ? " (final)" : "") + ": training on " +
      std::to_string(count()) + " shapes, " + std::to_string(t.epochs) + " epochs of " +
      std::to_string(steps_per_epoch) + " steps");
  const auto t0 = Clock::now();
  auto last_line = Clock::now();
  auto on_epoch = [&](const EpochReport& e) {
    if (e.epoch == e.epochs || Since(last_line) > 5.0 || e.epoch == 1) {
      // A training follows a whole-set round's chain: the next round is a whole-set one.
      const double after = AfterTraining(r, count(), count() - state.round_start);
      last_line = Clock::now();
      Say("round " + std::to_string(r) + " train  epoch " + std::to_string(e.epoch) + "/" +
          std::to_string(e.epochs) + "  rec " + FormatShort(e.reconstruction) + "  gauss " +
          FormatShort(e.gaussian) + "  energy " + FormatShort(e.energy) +
          (final_round ? "  lr " + FormatShort(e.learning_rate) : "") + "  ETA " +
          FormatDuration(e.eta_seconds) +
          (final_round ? EtaRun(e.eta_seconds)
           : after < 0 ? ""
                       : EtaRun(e.eta_seconds + after)));
    }
    return true;
  };
  // The final model must reconstruct every landmark no worse than the round-0 model did.
  std::function<bool()> may_stop_early;
  std::vector<int64_t> behind;  // the landmarks behind round 0's at the last check
  std::vector<double> round0;
  const std::vector<MatrixX3d> landmarks(shapes.begin(), shapes.begin() + info.landmarks);
  bool held_off = false;
  if (final_round && config.augment.final_until_landmarks && r > 0) {
    Result<ShapeVae> first = LoadCheckpoint(0);
    if (!first.ok()) return first.status();
    Result<std::vector<double>> e = first->ReconstructionErrors(landmarks);
    if (!e.ok()) return e.status();
    round0 = *e;
    may_stop_early = [&]() {
      Result<std::vector<double>> now = vae->ReconstructionErrors(landmarks);
      behind.clear();
      if (!now.ok()) return true;  // cannot judge: let the patience decide
      for (size_t k = 0; k < round0.size(); ++k)
        if ((*now)[k] > round0[k]) {
          if (!held_off)
            Say("round " + std::to_string(r) +
                " (final): the reconstruction plateaued but landmark " + std::to_string(k) +
                " is at " + FormatShort((*now)[k]) +
                " of its diagonal (round 0: " + FormatShort(round0[k]) + "); training on");
          held_off = true;
          behind.push_back(static_cast<int64_t>(k));
        }
      return behind.empty();
    };
  }
  const auto anchors_behind = [&]() { return behind; };
  if (Distributed()) GLASS_RETURN_IF_ERROR(SendOrder(OrderKind::kTrain, *vae, &t));
  Result<TrainSummary> s = vae->Train(Loop(), t, on_epoch, "", cb.stop, may_stop_early,
                                      anchors_behind, workers ? workers->comm : nullptr);
  if (!s.ok())
    return Status(s.status().code(),
                  "round " + std::to_string(r) + " training: " + s.status().message());
  if (s->interrupted) return Status::Ok();  // the caller sees Stopped()
  if (s->epochs_run > 0)
    seconds_per_step = Since(t0) / (static_cast<double>(s->epochs_run) * steps_per_epoch);
  GLASS_RETURN_IF_ERROR(vae->Save(folder.checkpoint(r)));
  // Older round checkpoints beyond keep_checkpoints: files this run wrote, named by round (with
  // chain_steps > 1 only every c-th round has one). Round 0's stays: it is the reference of the
  // final training (final_until_landmarks).
  if (const int keep = config.augment.keep_checkpoints; keep > 0)
    for (int old = r - 1, kept = 1; old >= 1; --old) {
      if (!fs::exists(folder.checkpoint(old))) continue;
      if (kept < keep) {
        ++kept;
        continue;
      }
      std::error_code ec;
      fs::remove(folder.checkpoint(old), ec);
    }
  std::string decays;
  if (s->rate_decays > 0) {
    decays = " (" + std::to_string(s->rate_decays) + " held-off plateau" +
             (s->rate_decays == 1 ? "" : "s") + ": learning rate " +
             FormatShort(s->last.learning_rate);
    for (size_t k = 0; k < s->anchor_weights.size(); ++k)
      if (s->anchor_weights[k] > 1)
        decays += ", landmark " + std::to_string(k) + " ×" + std::to_string(s->anchor_weights[k]);
    decays += ")";
  }
  Say("round " + std::to_string(r) + " trained " + std::to_string(s->epochs_run) + " epochs in " +
      FormatDuration(Since(t0)) + (s->early_stopped ? " (early stop)" : "") + decays +
      ": reconstruction " + FormatShort(s->last.reconstruction));
  if (!round0.empty()) {
    Result<std::vector<double>> now = vae->ReconstructionErrors(landmarks);
    if (!now.ok()) return now.status();
    double worst = 0, worst0 = 0;
    int behind = 0;
    for (size_t k = 0; k < round0.size(); ++k) {
      worst = std::max(worst, (*now)[k]);
      worst0 = std::max(worst0, round0[k]);
      behind += (*now)[k] > round0[k];
    }
    Say("round " + std::to_string(r) + " (final): worst landmark reconstruction " +
        FormatShort(worst) + " of the diagonal (round 0: " + FormatShort(worst0) + "); " +
        std::to_string(behind) + " of " + std::to_string(round0.size()) +
        " landmarks worse than under the round-0 model");
  }
  if (r == 0) {
    // Landmark lines, with their codes under the round-0 model (rewritten from the header: a
    // killed earlier attempt may have left some).
    Result<Eigen::MatrixXd> Z = vae->Encode(Loop());
    if (!Z.ok()) return Z.status();
    const int k = config.augment.eigen_directions, K = static_cast<int>(config.vae.latent_dim);
    std::vector<ManifestRow> rows(count());
    for (int id = 0; id < count(); ++id) {
      rows[id].id = rows[id].root = id;
      rows[id].file = RunFolder::ShapeFile(id);
      rows[id].code = Z->row(id).transpose();
    }
    GLASS_RETURN_IF_ERROR(folder.WriteManifest(rows, k, K));
  }
  return Status::Ok();
}

Status Runner::ExplorePhase() {
  const int r = state.round, round_start = state.round_start, target = config.augment.target;
  Result<ShapeVae> vae = LoadCheckpoint(ModelRound(r));
  if (!vae.ok()) return vae.status();
  // The round's seeds are [seed_begin, round_start): the whole set, or a chain round's.
  const int seed_begin = SeedBegin(r, round_start);
  // ... explored and committed in augment.seed_order: position p is seed order[p].
  const std::vector<int> order = RoundSeedOrder(config.augment.seed_order, seed_begin, round_start);
  const int seeds = static_cast<int>(order.size());

  // Resume: attempts of this round whose shape is not in the manifest were cut by a kill.
  Result<std::vector<AttemptRow>> attempts = folder.ReadAttempts();
  if (!attempts.ok()) return attempts.status();
  int next = 0;  // the first position not yet committed
  for (size_t i = 0; i < attempts->size(); ++i) {
    const AttemptRow& a = (*attempts)[i];
    if (a.round != r) continue;
    // The first cut one: drop it and everything after.
    if (next >= seeds || a.seed != order[next] || a.id >= count()) {
      attempts->resize(i);
      GLASS_RETURN_IF_ERROR(folder.WriteAttempts(*attempts));
      break;
    }
    ++next;
  }
  // Shapes of this round beyond the attempts (a kill between the two writes cannot leave any,
  // attempts are written first) would be a foreign edit.
  RunAppender attempts_out, manifest_out;
  GLASS_RETURN_IF_ERROR(attempts_out.Open(folder.attempts()));
  GLASS_RETURN_IF_ERROR(manifest_out.Open(folder.manifest()));

  const RoundSeeds round_seeds = MakeRoundSeeds(*vae, Loop(), round_start);
  // augment.orientations = landmarks / output: accepted shapes turned onto a landmark
  // (orientation.h), in the loop too / in the set written only.
  const bool orient = config.augment.orientations != OrientationMode::kKeep;
  // augment.selection = farthest: of a seed's accepted candidates, the farthest from the set.
  const bool farthest = config.augment.selection == CandidateSelection::kFarthest;
  std::vector<MatrixX3d> landmarks;  // the turns' targets (none: OrientFarthest keeps the shape)
  if (orient) landmarks.assign(shapes.begin(), shapes.begin() + info.landmarks);
  if (orient || farthest) {
    const std::vector<MatrixX3d> added =
        NormalizeEach(std::vector<MatrixX3d>(shapes.begin() + normalized.size(), shapes.end()));
    normalized.insert(normalized.end(), added.begin(), added.end());
  }
  int turned = 0;  // shapes this invocation committed turned in this round

  const auto t0 = Clock::now();
  auto last_line = Clock::now();
  int accepted = 0, rejected = 0, failed = 0, seen = 0;  // failed: of the rejected, by a Status
  double sum_before = 0, sum_after = 0, sum_alpha = 0;
  Status status;
  // Seconds to the end of the run with `left` seeds of this round to go.
  auto ExploreEta = [&](int left) {
    const int n = count() + left;
    const double after = AfterTraining(r, n, n - round_start);
    if (after < 0) return -1.0;
    const bool more = n < target && r < config.augment.max_rounds;
    const bool trains = more ? TrainsAfter(r) : config.augment.final_training;
    return seconds_per_seed * left + (trains ? seconds_per_step * RoundSteps(r, n, !more) : 0.0) +
           (more ? after : 0.0);
  };
  auto progress = [&](bool final) {
    const double rate = seen / std::max(Since(t0), 1e-9);
    if (seen > 0) seconds_per_seed = 1.0 / rate;
    const int remaining = std::max(0, std::min(seeds - next - seen, target - count()));
    Say("round " + std::to_string(r) + (final ? " done" : "") + "  seeds " +
        std::to_string(next + seen) + "/" + std::to_string(seeds) + "  set " +
        std::to_string(count()) + "/" + std::to_string(target) + "  accepted " +
        std::to_string(accepted) + " rejected " + std::to_string(rejected) +
        (failed ? " (" + std::to_string(failed) + " failed)" : "") +
        (orient ? " turned " + std::to_string(turned) : "") + "  E " +
        FormatShort(seen ? sum_before / seen : 0) + " -> " +
        FormatShort(accepted ? sum_after / accepted : 0) + "  alpha " +
        FormatShort(seen ? sum_alpha / seen : 0) + "  " + FormatShort(rate) + " seeds/s  " +
        (final ? "in " + FormatDuration(Since(t0))
               : "ETA round " + FormatDuration(remaining / rate)) +
        "  run " + FormatDuration(Since(start)) + (final ? "" : EtaRun(ExploreEta(remaining))));
  };
  // The round's first line; `how`: its workers.
  auto announce = [&](const std::string& how) {
    Say("round " + std::to_string(r) + ": exploring " + std::to_string(seeds - next) + " seeds" +
        (next > 0 ? " (resumed, " + std::to_string(next) + " done)" : "") +
        (seed_begin > 0 ? " (chain: the shapes round " + std::to_string(r - 1) + " added)" : "") +
        ", set " + std::to_string(count()) + "/" + std::to_string(target) + ", " + how);
  };
  // Commits seed i's result: its attempt line, and when accepted its shape file, then its
  // manifest line (a manifest line always names a complete shape).
  auto commit = [&](int i, SeedResult res) -> Status {
    // In seed order on rank 0, so the choices depend only on the set before it: which candidate
    // (selection farthest; under mmr the result carries only its winner) and its orientation.
    Oriented o;
    if (orient || farthest) res = FarthestCandidate(std::move(res), landmarks, normalized, &o);
    // After the choice: under farthest an alternative may be accepted where MMR's winner was not.
    const int id = res.accepted ? count() : -1;
    MatrixX3d projected;  // output: the loop's copy
    if (res.accepted && TurnsOutputOnly()) projected = res.shape;
    if (res.accepted && (orient || farthest)) {
      res.shape = std::move(o.shape);
      normalized.push_back(std::move(o.normalized));
      turned += o.landmark >= 0;
    }
    const AttemptRow a = AttemptRowOf(res, r, i, id);
    GLASS_RETURN_IF_ERROR(attempts_out.Append(FormatAttemptRow(a)));
    ++seen;
    sum_before += res.energy_before;
    sum_alpha += res.alpha;
    if (res.accepted) {
      // The shape files first: a manifest line always names complete shapes.
      if (TurnsOutputOnly())
        GLASS_RETURN_IF_ERROR(WriteMesh(folder.loop_shape(id), {projected, F}));
      GLASS_RETURN_IF_ERROR(WriteMesh(folder.shape(id), {res.shape, F}));
      const ManifestRow m = ManifestRowOf(res, r, i, id, root[i]);
      GLASS_RETURN_IF_ERROR(
          manifest_out.Append(FormatManifestRow(m, config.augment.eigen_directions)));
      shapes.push_back(std::move(res.shape));
      if (TurnsOutputOnly()) loop.push_back(std::move(projected));
      root.push_back(root[i]);
      shape_round.push_back(r);
      ++accepted;
      sum_after += res.energy_after;
      if (cb.on_shape) cb.on_shape(id);
    } else {
      ++rejected;
      if (res.outcome == ProjectionOutcome::kFailed) {
        // A numerical failure, not an energy above the reject threshold: say why, for the
        // round's first few (the attempt row has no room for a message).
        if (++failed <= kFailuresShown)
          Say("round " + std::to_string(r) + ": seed " + std::to_string(i) +
              " failed: " + (res.status.message().empty() ? "no message" : res.status.message()) +
              (failed == kFailuresShown ? " (further failures of this round are only counted)"
                                        : ""));
      }
    }
    if (Since(last_line) > 2.0) {
      last_line = Clock::now();
      progress(false);
    }
    return Status::Ok();
  };
  if (Distributed()) {
    // Blocks of the round's positions spread over the ranks (position p on rank p mod N), each
    // sent with its seeds, gathered, committed in order: the same files as one process for every
    // N, up to the timing columns.
    const int ranks = workers->comm->size();
    const int block = ranks * std::max(1, threads) * 2;
    announce(std::to_string(ranks) + " ranks x " + std::to_string(threads) + " threads");
    GLASS_RETURN_IF_ERROR(SendOrder(OrderKind::kExplore, *vae, nullptr));
    const AugmentOptions& a = config.augment;
    for (int i = next;;) {
      const bool go = status.ok() && i < seeds && count() < target && !Stopped();
      const int end = go ? std::min(seeds, i + block) : i;
      const std::vector<int> block_seeds(order.begin() + i, order.begin() + end);
      ByteWriter control;
      control.Put<int32_t>(i);
      control.Put<int32_t>(end);
      for (const int seed : block_seeds) control.Put<int32_t>(seed);
      workers->Send(control.Take());
      if (!go) break;
      std::vector<std::string> all;
      const std::string mine =
          ExploreBlock(*vae, round_seeds, a, r, block_seeds, i, 0, ranks, threads);
      const Status gathered = workers->comm->Gather(mine, &all);
      if (!gathered.ok()) workers->comm->Abort("exploration: " + gathered.message(), 1);
      std::map<int, SeedResult> results;
      for (int k = 0; k < ranks && status.ok(); ++k) {
        ByteReader in(all[k]);
        for (int32_t id; status.ok() && in.Get(&id);) {
          char ok = 0;
          SeedResult res;
          std::string error;
          if (!in.Get(&ok) || (ok ? !ReadSeedResult(&in, &res) : !in.GetBytes(&error)) || id < i ||
              id >= end || id % ranks != k)
            status =
                Status(StatusCode::kIoError, "round " + std::to_string(r) +
                                                 ": a bad message from rank " + std::to_string(k));
          else if (!ok)
            status = Status(StatusCode::kNumericalError, "round " + std::to_string(r) + ", seed " +
                                                             std::to_string(order[id]) + " (rank " +
                                                             std::to_string(k) + "): " + error);
          else
            results.emplace(id, std::move(res));
        }
      }
      for (; i < end && count() < target && status.ok(); ++i) {
        if (!results.count(i)) {
          status = Status(StatusCode::kIoError,
                          "round " + std::to_string(r) + ": seed " + std::to_string(order[i]) +
                              " missing from rank " + std::to_string(i % ranks));
          break;
        }
        status = commit(order[i], std::move(results[i]));
      }
      i = end;
    }
    GLASS_RETURN_IF_ERROR(status);
  } else {
    const int pool_size = std::max(1, std::min(threads, seeds - next));
    std::mutex mu;
    std::condition_variable cv;
    std::map<int, SeedResult> done;
    std::atomic<int> next_seed{next};
    std::atomic<bool> quit{false};
    Status worker_error;  // an exception from a seed (a bug or an allocation failure), under mu
    auto work = [&] {
      const ScopedThreads one(1);  // torch, OpenMP: each worker on its own thread only
      for (int i; !quit && (i = next_seed++) < seeds;) {
        std::string error;
        SeedResult res = ExploreSeedOf(*vae, round_seeds, config.augment, r, order[i], &error);
        if (!error.empty()) {
          std::lock_guard<std::mutex> lock(mu);
          worker_error =
              Status(StatusCode::kNumericalError, "round " + std::to_string(r) + ", seed " +
                                                      std::to_string(order[i]) + ": " + error);
          quit = true;
          cv.notify_all();
          return;
        }
        {
          std::lock_guard<std::mutex> lock(mu);
          done.emplace(i, std::move(res));
        }
        cv.notify_all();
      }
    };
    std::vector<std::thread> pool;
    for (int w = 0; w < pool_size; ++w) pool.emplace_back(work);

    announce(std::to_string(pool_size) + " workers");
    for (int i = next; i < seeds && count() < target && status.ok(); ++i) {
      SeedResult res;
      {
        std::unique_lock<std::mutex> lock(mu);
        while (!done.count(i) && !Stopped() && worker_error.ok())
          cv.wait_for(lock, std::chrono::milliseconds(100));
        if (!worker_error.ok()) {
          status = worker_error;
          break;
        }
        if (Stopped()) break;
        res = std::move(done[i]);
        done.erase(i);
      }
      status = commit(order[i], std::move(res));
    }
    quit = true;
    for (std::thread& t : pool) t.join();
    GLASS_RETURN_IF_ERROR(status);
  }
  summary.accepted += accepted;
  summary.rejected += rejected;
  if (Stopped()) return Status::Ok();
  progress(true);
  summary.rounds = r;
  if (count() >= target || r >= config.augment.max_rounds) {
    RunState s = state;
    s.phase = RunPhase::kFinal;
    s.reached_target = count() >= target;
    return SetState(s);
  }
  if (!TrainsAfter(r)) return SetState({RunPhase::kExplore, r + 1, count(), false});
  return SetState({RunPhase::kTrain, r, round_start, false});
}

Status Runner::FinalPhase() {
  const int r = state.round;
  // The model of the final set: one more training round, or the last one's checkpoint.
  if (config.augment.final_training && !fs::exists(folder.checkpoint(r))) {
    GLASS_RETURN_IF_ERROR(TrainPhase(true));
    if (Stopped()) return Status::Ok();
  }
  if (workers) workers->Release();  // the rest is rank 0's alone
  const int last = fs::exists(folder.checkpoint(r)) ? r : ModelRound(r);
  Result<ShapeVae> vae = LoadCheckpoint(last);
  if (!vae.ok()) return vae.status();
  GLASS_RETURN_IF_ERROR(vae->Save(folder.model()));
  Result<Eigen::MatrixXd> Z = vae->Encode(Loop());
  if (!Z.ok()) return Z.status();
  Codes codes{{}, *Z};
  for (int id = 0; id < count(); ++id) codes.ids.push_back(std::to_string(id));
  GLASS_RETURN_IF_ERROR(WriteFileAtomic(folder.codes(), FormatCodesCsv(codes)));
  if (config.augment.npz) {
    GLASS_RETURN_IF_ERROR(
        WriteShapesNpz(folder.npz(), NumberedShapes(shapes, F)));  // shape ids are 0…N−1
  }

  if (config.augment.high_res && info.decimated) {
    // Each shape is carried to the input resolution with its root landmark's full-resolution
    // pose as the rest; existing outputs are skipped, so an interrupted transfer resumes.
    Result<std::vector<int>> map = ReadIndexMap(folder.map());
    if (!map.ok()) return map.status();
    std::error_code ec;
    fs::create_directories(folder.shapes_highres(), ec);
    if (ec)
      return IoError(folder.shapes_highres() + ": cannot create folder (" + ec.message() + ")");
    std::map<int, std::unique_ptr<HighResTransfer>> transfers;
    std::map<int, MatrixX3i> high_faces;
    const auto t0 = Clock::now();
    auto last_line = Clock::now();
    for (int id = 0; id < count(); ++id) {
      if (Stopped()) return Status::Ok();
      const std::string dst = folder.shape_highres(id);
      if (fs::exists(dst)) continue;
      const int lm = root[id];
      if (!transfers.count(lm)) {
        Result<Mesh> rest = ReadMesh(folder.landmark_highres(lm));
        if (!rest.ok()) return rest.status();
        Result<HighResTransfer> t = HighResTransfer::Create(*rest, *map, F);
        if (!t.ok()) return t.status();
        transfers[lm] = std::make_unique<HighResTransfer>(std::move(*t));
        high_faces[lm] = rest->F;
      }
      MatrixX3d high;
      if (id < info.landmarks) {
        Result<Mesh> m = ReadMesh(folder.landmark_highres(id));
        if (!m.ok()) return m.status();
        high = m->V;
      } else {
        const SolveReport rep = transfers[lm]->Transfer(shapes[id], &high);
        if (!rep.status.ok() && rep.status.code() != StatusCode::kNoConvergence)
          return Status(rep.status.code(), "high-res transfer of shape " + std::to_string(id) +
                                               ": " + rep.status.message());
      }
      GLASS_RETURN_IF_ERROR(WriteMesh(dst, {high, high_faces[lm]}));
      if (Since(last_line) > 5.0) {
        last_line = Clock::now();
        const double rate = (id + 1) / Since(t0);
        Say("high-res transfer  " + std::to_string(id + 1) + "/" + std::to_string(count()) +
            "  ETA " + FormatDuration((count() - id - 1) / rate));
      }
    }
    Say("high-res transfer: " + std::to_string(count()) + " shapes in shapes-highres/");
  }
  RunState s = state;
  s.phase = RunPhase::kDone;
  return SetState(s);
}

}  // namespace

bool IsAugmentRun(const std::string& out) { return RunFolder::IsRun(out); }

namespace {

// A run opened to change its settings (not to run it): locked for the edit, its files read.
struct RunEdit {
  RunFolder folder;
  FolderLock lock;
  RunConfig config;
  RunInfo info;
  RunState state;
  ConfigNode root;  // config.json as read; SaveConfig writes `config` back into it

  Status SaveConfig() {
    WriteRunConfig(config, &root);
    return WriteFileAtomic(folder.config(), root.Dump() + "\n");
  }
};

Result<RunEdit> OpenRunEdit(const std::string& out) {
  if (!IsAugmentRun(out)) return InvalidArgument(out + " holds no glass augment run");
  const RunFolder folder(out);
  Result<FolderLock> lock = folder.Lock();
  if (!lock.ok()) return lock.status();
  RunConfig config;
  RunInfo info;
  RunState state;
  Result<ConfigNode> root = ReadRunFolder(folder, &config, &info, &state);
  if (!root.ok()) return root.status();
  return RunEdit{folder, std::move(lock).value(), config, info, state, *root};
}

}  // namespace

Status RequestHighResTransfer(const std::string& out) {
  Result<RunEdit> run = OpenRunEdit(out);
  if (!run.ok()) return run.status();
  if (!run->info.decimated)
    return InvalidArgument(out + ": the input was not decimated (" +
                           std::to_string(run->info.input_vertices) +
                           " vertices); the shapes are at its resolution already");
  if (run->config.augment.high_res) return Status::Ok();
  run->config.augment.high_res = true;
  GLASS_RETURN_IF_ERROR(run->SaveConfig());
  if (run->state.phase != RunPhase::kDone) return Status::Ok();  // the final phase will transfer
  RunState state = run->state;
  state.phase = RunPhase::kFinal;  // re-entered: model and codes are unchanged
  return run->folder.WriteState(state);
}

Status GrowAugmentRun(const std::string& out, int target) {
  Result<RunEdit> run = OpenRunEdit(out);
  if (!run.ok()) return run.status();
  const RunFolder& folder = run->folder;
  const RunConfig& config = run->config;
  const RunState& state = run->state;
  Result<std::vector<ManifestRow>> manifest =
      folder.ReadManifest(config.augment.eigen_directions, static_cast<int>(config.vae.latent_dim));
  if (!manifest.ok()) return manifest.status();
  const int count = static_cast<int>(manifest->size());
  const bool finished = state.phase == RunPhase::kDone || state.phase == RunPhase::kFinal;
  // A repeat after a kill finds the new target written and the state not yet reset.
  if (target < config.augment.target ||
      (target == config.augment.target && !(finished && count < target)))
    return InvalidArgument(out + ": --target " + std::to_string(target) +
                           " does not grow the run (its target is " +
                           std::to_string(config.augment.target) + ")");
  if (finished && !state.reached_target)
    return InvalidArgument(out + ": the run ended at augment.max_rounds = " +
                           std::to_string(config.augment.max_rounds) + " with " +
                           std::to_string(count) + " shapes; growing it needs more rounds");
  const int model_round = config.augment.ModelRound(state.round);
  if (finished && state.round >= 1 && !fs::exists(folder.checkpoint(model_round)))
    return InvalidArgument(out + ": " + folder.checkpoint(model_round) +
                           " was pruned (keep_checkpoints); round " + std::to_string(state.round) +
                           " cannot be explored further");
  run->config.augment.target = target;
  GLASS_RETURN_IF_ERROR(run->SaveConfig());
  if (!finished) return Status::Ok();
  // The final phase's outputs; the transfers of shapes-highres/ stay valid (one per shape).
  for (const std::string& f :
       {folder.checkpoint(state.round), folder.model(), folder.codes(), folder.npz()}) {
    std::error_code ec;
    fs::remove(f, ec);
    if (ec) return IoError(f + ": cannot remove (" + ec.message() + ")");
  }
  return folder.WriteState({RunPhase::kExplore, state.round, state.round_start, false});
}

Status CreateAugmentRun(const std::string& out, const Dataset& input, const std::string& source,
                        const RunConfig& config_in, bool force) {
  RunConfig config = config_in;
  GLASS_RETURN_IF_ERROR(config.vae.Validate());  // its own ranges before eigen_directions' bound
  GLASS_RETURN_IF_ERROR(config.train.Validate());
  GLASS_RETURN_IF_ERROR(config.augment.Validate());
  GLASS_RETURN_IF_ERROR(ProjectionOptionsFor(config.augment).status());
  if (input.num_poses() == 0) return InvalidArgument(source + ": no poses");
  if (input.num_vertices() < AugmentOptions::kMinVertices)
    return InvalidArgument(source + ": poses of " + std::to_string(input.num_vertices()) +
                           " vertices; glass augment needs at least " +
                           std::to_string(AugmentOptions::kMinVertices));
  const bool mirror = config.augment.symmetry == SymmetryMode::kMirror;
  const int landmarks = input.num_poses() * (mirror ? 2 : 1);
  if (config.augment.target < landmarks)
    return InvalidArgument("augment.target = " + std::to_string(config.augment.target) +
                           " is smaller than the " + std::to_string(landmarks) + " landmarks of " +
                           source + (mirror ? " with their mirror images" : ""));
  if (config.augment.eigen_directions > config.vae.latent_dim)
    return InvalidArgument(
        "augment.eigen_directions = " + std::to_string(config.augment.eigen_directions) +
        " exceeds vae.latent_dim = " + std::to_string(config.vae.latent_dim));
  Dataset data = input;
  // Before the decimation: a folder that may not be replaced is an error at once.
  GLASS_RETURN_IF_ERROR(CheckCreatable(out, AugmentRunKind(), force));
  RunInfo info;
  info.source = source;
  info.landmarks = data.num_poses();
  info.input_vertices = data.num_vertices();
  std::vector<MatrixX3d> low = data.poses;
  MatrixX3i F = data.F;
  std::vector<int> map;
  if (data.num_vertices() > config.augment.vertices) {
    DecimationOptions d;
    d.target_vertices = config.augment.vertices;
    Result<Decimation> dec = DecimateKeepingVertices(data.mesh(0), d);
    if (!dec.ok())
      return Status(dec.status().code(),
                    source + ": cannot decimate to " + std::to_string(config.augment.vertices) +
                        " vertices: " + dec.status().message() +
                        " (or run at the input's resolution: augment.vertices = " +
                        std::to_string(data.num_vertices()) + ", --vertices on the command line)");
    F = dec->low.F;
    map = dec->to_original;
    for (MatrixX3d& P : low) P = RestrictToSubset(P, map);
    info.decimated = true;
  }
  // augment.symmetry = mirror: the mirror images join the landmarks here, made at the working
  // resolution (where the run's shapes live) and carried to the input's like every shape
  // (HighResTransfer with the landmark as the rest), so that they are landmarks in every respect.
  std::string log_start;
  if (mirror) {
    const int L = input.num_poses();
    Result<MirrorMap> m = FindMirrorMap(low, F);
    if (!m.ok())
      return Status(m.status().code(),
                    source + ": augment.symmetry = mirror: " + m.status().message());
    for (int k = 0; k < L; ++k) {
      low.push_back(Mirror(low[k], F, *m));
      data.files.push_back("mirror of " + input.files[k]);
      // Where the map folds, two vertices land on one point: such a rest has no ARAP energy.
      if (Status ok = CheckRestMesh(low.back(), F, source + ": " + data.files.back()); !ok.ok())
        return Status(ok.code(), ok.message() +
                                     " (the symmetry map folds there: run without "
                                     "augment.symmetry = mirror)");
      if (!info.decimated) {
        data.poses.push_back(low.back());
        continue;
      }
      Result<HighResTransfer> t = HighResTransfer::Create(input.mesh(k), map, F);
      if (!t.ok()) return t.status();
      MatrixX3d high;
      const SolveReport rep = t->Transfer(low.back(), &high);
      if (!rep.status.ok() && rep.status.code() != StatusCode::kNoConvergence)
        return Status(rep.status.code(),
                      source + ": " + data.files.back() +
                          ": the high-res transfer failed: " + rep.status.message());
      data.poses.push_back(std::move(high));
    }
    info.landmarks = 2 * L;
    log_start = "mirror images: landmarks " + std::to_string(L) + "–" + std::to_string(2 * L - 1) +
                " mirror 0–" + std::to_string(L - 1) + " (symmetry map on landmark " +
                std::to_string(m->reference) + ": reflection residual " +
                FormatShort(m->reflection_residual) + ", fit residual " +
                FormatShort(m->fit_residual) + " of the diagonal, median edge change " +
                FormatShort(m->edge_change) + ", " + FormatDuration(m->seconds) + ")\n";
  }
  info.vertices = static_cast<int>(low[0].rows());
  config.vae.num_vertices = info.vertices;
  GLASS_RETURN_IF_ERROR(config.vae.Validate());

  // Built in a staging folder and renamed: a folder either is a complete new run or is not there.
  return RunFolder::Create(out, force, [&](const RunFolder& tmp) -> Status {
    std::error_code ec;
    std::vector<std::string> dirs = {tmp.shapes(), tmp.checkpoints()};
    if (config.augment.orientations == OrientationMode::kOutput) dirs.push_back(tmp.loop_shapes());
    for (const std::string& d : dirs)
      if (!fs::create_directories(d, ec))
        return IoError(d + ": cannot create folder (" + ec.message() + ")");
    std::string listing = "# landmark id, source file\n";
    for (int id = 0; id < info.landmarks; ++id) {
      GLASS_RETURN_IF_ERROR(WriteMesh(tmp.shape(id), {low[id], F}));
      listing += std::to_string(id) + " " + data.files[id] + "\n";
    }
    GLASS_RETURN_IF_ERROR(WriteFileAtomic(tmp.landmarks(), listing));
    if (info.decimated) {
      GLASS_RETURN_IF_ERROR(WriteIndexMap(tmp.map(), map));
      if (!fs::create_directories(tmp.landmarks_highres(), ec))
        return IoError(tmp.landmarks_highres() + ": cannot create folder (" + ec.message() + ")");
      for (int id = 0; id < info.landmarks; ++id)
        GLASS_RETURN_IF_ERROR(WriteMesh(tmp.landmark_highres(id), data.mesh(id)));
    }
    ConfigNode root, run;
    WriteRunConfig(config, &root);
    WriteConfig(info, &run);
    root.SetSection("run", run);
    GLASS_RETURN_IF_ERROR(WriteFileAtomic(tmp.config(), root.Dump() + "\n"));
    GLASS_RETURN_IF_ERROR(tmp.WriteManifest({}, config.augment.eigen_directions,
                                            static_cast<int>(config.vae.latent_dim)));
    GLASS_RETURN_IF_ERROR(tmp.WriteAttempts({}));
    return WriteFileAtomic(tmp.log(), log_start);
  });
}

namespace {

// An MPI job's rank > 0: follows rank 0's orders until it stops the job.
Result<AugmentSummary> RunWorker(const Comm& comm, int threads_flag) {
  const auto start = Clock::now();
  MatrixX3i F;
  std::vector<MatrixX3d> shapes;
  auto bad = [&](const std::string& what) {
    comm.Abort("a bad order from rank 0 (" + what + ")", 1);
  };
  for (;;) {
    std::string order;
    const Status got = comm.Broadcast(&order);
    if (!got.ok()) comm.Abort("cannot receive rank 0's order: " + got.message(), 1);
    ByteReader in(order);
    OrderKind kind = OrderKind::kStop;
    if (!in.Get(&kind)) bad("empty");
    if (kind == OrderKind::kStop) break;
    std::string config_text, model_bytes;
    int32_t round = 0, round_start = 0, from = 0, added = 0;
    if (!in.GetBytes(&config_text) || !in.Get(&round) || !in.Get(&round_start) || !in.Get(&from) ||
        !in.Get(&added) || from != static_cast<int>(shapes.size()) || added < 0)
      bad("header");
    if (from == 0 && !in.GetMatrix(&F)) bad("faces");
    for (int k = 0; k < added; ++k) {
      MatrixX3d X;
      if (!in.GetMatrix(&X)) bad("shape");
      shapes.push_back(std::move(X));
    }
    if (!in.GetBytes(&model_bytes)) bad("model");
    RunConfig config;
    Result<ConfigNode> root = ConfigNode::Parse(config_text, "rank 0's config");
    if (!root.ok() || !ReadRunConfig(*root, &config).ok()) bad("config");
    Result<ShapeVae> vae = ShapeVae::FromBytes(model_bytes, "rank 0's model", config.train.device);
    if (!vae.ok()) bad(vae.status().message());
    const int threads = ResolveThreads(threads_flag, config.augment.threads);
    if (kind == OrderKind::kTrain) {
      std::string train_text;
      TrainOptions train;
      if (!in.GetBytes(&train_text)) bad("training options");
      Result<ConfigNode> tn = ConfigNode::Parse(train_text, "rank 0's training options");
      if (!tn.ok() || !ReadConfig(*tn, &train).ok()) bad("training options");
      train.threads = threads;
      // Its errors are rank 0's too (every rank takes the same steps); rank 0 reports them.
      (void)vae->Train(shapes, train, {}, "", nullptr, {}, {}, &comm);
      continue;
    }
    if (kind != OrderKind::kExplore || round_start > static_cast<int>(shapes.size())) bad("kind");
    const RoundSeeds round_seeds = MakeRoundSeeds(*vae, shapes, round_start);
    for (;;) {
      std::string control;
      const Status c = comm.Broadcast(&control);
      if (!c.ok()) comm.Abort("cannot receive rank 0's block: " + c.message(), 1);
      ByteReader block(control);
      int32_t begin = 0, end = 0;
      if (!block.Get(&begin) || !block.Get(&end)) bad("block");
      if (end <= begin) break;
      if (end - begin > round_start) bad("block");
      std::vector<int> block_seeds(end - begin);
      for (int& seed : block_seeds) {
        int32_t s = 0;
        if (!block.Get(&s) || s < 0 || s >= round_start) bad("block seeds");
        seed = s;
      }
      std::vector<std::string> unused;
      const Status g =
          comm.Gather(ExploreBlock(*vae, round_seeds, config.augment, round, block_seeds, begin,
                                   comm.rank(), comm.size(), threads),
                      &unused);
      if (!g.ok()) comm.Abort("cannot send seeds to rank 0: " + g.message(), 1);
    }
  }
  AugmentSummary sum;
  sum.seconds = Since(start);
  return sum;
}

Result<AugmentSummary> RunAsRoot(const std::string& out, const AugmentCallbacks& callbacks,
                                 int threads, Workers* workers) {
  if (!IsAugmentRun(out)) return InvalidArgument(out + " holds no glass augment run");
  Runner run(out);
  run.workers = workers;
  run.cb = callbacks;
  // One process at a time: a second run or --resume on the folder gets a clear error.
  Result<FolderLock> lock = run.folder.Lock();
  if (!lock.ok()) return lock.status();
  GLASS_RETURN_IF_ERROR(run.Load());
  run.threads = ResolveThreads(threads, run.config.augment.threads);
  if (run.state.phase != RunPhase::kDone)
    run.Say("run " + run.out + ": " + std::to_string(run.count()) + " shapes, phase " +
            run.Phase() + " of round " + std::to_string(run.state.round) + ", target " +
            std::to_string(run.config.augment.target));
  while (run.state.phase != RunPhase::kDone && !run.Stopped()) {
    Status s;
    switch (run.state.phase) {
      case RunPhase::kTrain:
        s = run.TrainPhase(false);
        if (s.ok() && !run.Stopped())
          s = run.SetState({RunPhase::kExplore, run.state.round + 1, run.count(), false});
        break;
      case RunPhase::kExplore:
        s = run.ExplorePhase();
        break;
      case RunPhase::kFinal:
        s = run.FinalPhase();
        break;
      case RunPhase::kDone:
        break;
    }
    if (!s.ok()) {
      run.Say("error: " + s.message());
      return s;
    }
  }
  AugmentSummary& sum = run.summary;
  sum.shapes = run.count();
  sum.rounds = std::max(sum.rounds, run.state.round);
  sum.done = run.state.phase == RunPhase::kDone;
  sum.reached_target = sum.done ? run.state.reached_target : false;
  sum.interrupted = !sum.done;
  sum.seconds = Since(run.start);
  if (sum.done)
    run.Say("done: " + std::to_string(sum.shapes) + " shapes in " + run.folder.shapes() +
            (sum.reached_target ? "" : " (max_rounds reached below the target)") + ", " +
            FormatDuration(sum.seconds) + " this invocation");
  return sum;
}

}  // namespace

Result<AugmentSummary> RunAugmentation(const std::string& out, const AugmentCallbacks& callbacks,
                                       int threads, const Comm* comm) {
  if (comm && comm->size() > 1 && !comm->is_root()) return RunWorker(*comm, threads);
  Workers workers;
  if (comm) workers.comm = comm;
  Result<AugmentSummary> r = RunAsRoot(out, callbacks, threads, &workers);
  workers.Release();  // every exit, errors included: the workers wait for an order
  return r;
}

}  // namespace glass
