// The on-disk format of a glass augment run, owned here and used by every reader and writer (the
// run itself, glass eval, glass compare, the tests):
//
//   OUT/glass-folder    marker "glass augment run 1" (what makes OUT a run) and the run's lock
//   OUT/config.json     resolved config (vae, train, augment) and the run's inputs ("run")
//   OUT/state.json      phase and round (RunState)
//   OUT/landmarks.txt   landmark id → source file
//   OUT/shapes/         every shape of the set at working resolution, NNNNNN.obj; landmarks first
//   OUT/manifest.csv    one ManifestRow per shape
//   OUT/attempts.csv    one AttemptRow per explored seed, accepted or not
//   OUT/checkpoints/    round_RR.vae: the model trained at the end of round RR (0: landmarks)
//   OUT/model.vae       the final model; OUT/codes.csv its codes of every shape
//   OUT/shapes.npz      with augment.npz: every shape as one numpy archive (io/npz.h)
//   OUT/map.txt, OUT/landmarks-highres/, OUT/shapes-highres/   when the input was decimated
//   OUT/log.txt         the progress lines
//
// Rows parse to Status errors that name the file and line, never exceptions.
#pragma once

#include <Eigen/Core>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "augment/explore.h"
#include "common/status.h"
#include "io/config.h"
#include "io/owned_folder.h"

namespace glass {

// The folder kind of a run: its marker and the files glass writes in it.
const FolderKind& AugmentRunKind();

// What a run does next (state.json "phase").
enum class RunPhase {
  kTrain,    // train the model of `round` (round 0: on the landmarks)
  kExplore,  // explore the seeds of `round`
  kFinal,    // the final training, model.vae, codes.csv, high-res transfer
  kDone,
};
const EnumNames<RunPhase>& RunPhaseNames();  // train, explore, final, done

struct RunState {
  RunPhase phase = RunPhase::kTrain;
  int round = 0;
  int round_start = 0;          // set size when the exploration of `round` began
  bool reached_target = false;  // the set reached augment.target
};

// What became of a shape (manifest) or a seed (attempts).
enum class ShapeOutcome {
  kLandmark,         // an input pose
  kUnprojected,      // augment.project off: the candidate kept as it was
  kProjected,        // projected onto E_rel = τ
  kAlreadyFeasible,  // the candidate was already within τ
  kRejected,         // above the reject threshold (attempts only)
  kFailed,           // the projection failed (attempts only)
};
// landmark, unprojected, projected, already_feasible, rejected, failed ("already feasible", the
// name before issue 17, is read too).
const EnumNames<ShapeOutcome>& ShapeOutcomeNames();
ShapeOutcome OutcomeOf(const SeedResult& r);

// One line of manifest.csv: id,file,parent,root,round,outcome,energy_before,energy_after,alpha,
// predicted_energy,lambda_0…lambda_{k−1},z_0…z_{K−1}.
struct ManifestRow {
  int id = 0;
  std::string file;  // relative to the run: shapes/NNNNNN.obj
  int parent = -1;   // the seed's shape id; −1 for a landmark
  int root = 0;      // the root landmark
  int round = 0;     // the round that made it (0 for landmarks)
  ShapeOutcome outcome = ShapeOutcome::kLandmark;
  double energy_before = 0;     // E_rel(candidate | seed), exploration units
  double energy_after = 0;      // E_rel(shape | seed)
  double alpha = 0;             // step length of the winning candidate
  double predicted_energy = 0;  // ½α²Σβ̂²λ of the winner
  Eigen::VectorXd eigenvalues;  // k latent Hessian eigenvalues at the seed; empty (blank) for
                                // landmarks
  Eigen::VectorXd code;         // K: the code (landmarks: under the round-0 model)
};
std::string ManifestHeader(int k, int K);
std::string FormatManifestRow(const ManifestRow& row, int k);
// `where`: "FILE: line N" for messages.
Result<ManifestRow> ParseManifestRow(const std::string& line, int k, int K,
                                     const std::string& where);

// One line of attempts.csv: round,seed,id,outcome,energy_before,energy_after,alpha,
// predicted_energy,winner,halvings,seconds_encode…seconds_projection.
struct AttemptRow {
  int round = 1;
  int seed = 0;  // index of the seed in the round's starting set
  int id = -1;   // the new shape's id, −1 when not accepted
  ShapeOutcome outcome = ShapeOutcome::kFailed;
  double energy_before = 0, energy_after = 0, alpha = 0, predicted_energy = 0;
  int winner = 0;    // the winning candidate among the s samples
  int halvings = 0;  // SeedResult::halvings
  SeedTimings timings;
};
// The rows of seed `seed` of round `round` explored into `r`: its attempt (id −1 unless
// accepted), and, when accepted as shape `id` of root landmark `root`, its manifest row.
AttemptRow AttemptRowOf(const SeedResult& r, int round, int seed, int id);
ManifestRow ManifestRowOf(const SeedResult& r, int round, int seed, int id, int root);

std::string AttemptsHeader();
std::string FormatAttemptRow(const AttemptRow& row);
Result<AttemptRow> ParseAttemptRow(const std::string& line, const std::string& where);

// A run folder's paths and its typed files. Paths only until a method reads or writes.
class RunFolder {
 public:
  explicit RunFolder(const std::string& dir) : dir_(NormalizeFolder(dir)) {}

  // True when `dir` holds a glass augment run (its marker, not some file name).
  static bool IsRun(const std::string& dir) { return IsOwnedFolder(dir, AugmentRunKind()); }
  // Creates the run `out` atomically (CreateOwnedFolder): `fill` writes config, landmarks and
  // the empty manifest and attempts into the staging RunFolder; state.json starts at round 0.
  static Status Create(const std::string& out, bool force,
                       const std::function<Status(const RunFolder& staging)>& fill);
  // Takes the run's exclusive lock for the life of the returned object (a second process gets a
  // clear error).
  Result<FolderLock> Lock() const { return FolderLock::Acquire(dir_, AugmentRunKind()); }

  const std::string& dir() const { return dir_; }
  std::string Path(const std::string& rel) const { return dir_ + "/" + rel; }
  std::string config() const { return Path("config.json"); }
  std::string state() const { return Path("state.json"); }
  std::string landmarks() const { return Path("landmarks.txt"); }
  std::string manifest() const { return Path("manifest.csv"); }
  std::string attempts() const { return Path("attempts.csv"); }
  std::string log() const { return Path("log.txt"); }
  std::string model() const { return Path("model.vae"); }
  std::string codes() const { return Path("codes.csv"); }
  std::string npz() const { return Path("shapes.npz"); }
  std::string map() const { return Path("map.txt"); }
  std::string shapes() const { return Path("shapes"); }
  // augment.orientations = output: the loop's copy (as projected) of every shape past the
  // landmarks, loop-shapes/NNNNNN.obj; shapes/ holds the turned copies the set consists of.
  std::string loop_shapes() const { return Path("loop-shapes"); }
  std::string loop_shape(int id) const;
  std::string checkpoints() const { return Path("checkpoints"); }
  std::string landmarks_highres() const { return Path("landmarks-highres"); }
  std::string shapes_highres() const { return Path("shapes-highres"); }
  // shapes/NNNNNN.obj, as the manifest names it.
  static std::string ShapeFile(int id);
  std::string shape(int id) const { return Path(ShapeFile(id)); }
  std::string checkpoint(int round) const;
  std::string landmark_highres(int id) const;
  std::string shape_highres(int id) const;

  Result<RunState> ReadState() const;
  Status WriteState(const RunState& s) const;  // atomic
  // The source file of every landmark (landmarks.txt), in id order.
  Result<std::vector<std::string>> ReadLandmarkSources() const;
  // Every row, checked: the header for (k, K), ids 0, 1, … in order, files as ShapeFile(id).
  // A torn last line (a kill mid-write) is dropped from the file.
  Result<std::vector<ManifestRow>> ReadManifest(int k, int K) const;
  Result<std::vector<AttemptRow>> ReadAttempts() const;
  // Rewrites the whole file atomically.
  Status WriteManifest(const std::vector<ManifestRow>& rows, int k, int K) const;
  Status WriteAttempts(const std::vector<AttemptRow>& rows) const;

 private:
  std::string dir_;
};

// Appends rows to a run's manifest or attempts (or lines to its log), each flushed on its own:
// a kill leaves at most one torn last line, which the next ReadManifest / ReadAttempts drops.
class RunAppender {
 public:
  RunAppender() = default;
  RunAppender(const RunAppender&) = delete;
  RunAppender& operator=(const RunAppender&) = delete;
  ~RunAppender();
  Status Open(const std::string& path);
  Status Append(const std::string& line);

 private:
  std::string path_;
  std::FILE* f_ = nullptr;
};

}  // namespace glass
