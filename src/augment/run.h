// A GLASS augmentation run (paper Algorithm 1 and the outer loop of Sec. 3.3) as a resumable job
// over an output folder:
//
//   OUT/config.json     resolved config (vae, train, augment) and the run's inputs ("run")
//   OUT/landmarks.txt   landmark id → source file
//   OUT/shapes/         every shape of the set at working resolution, NNNNNN.obj; landmarks first
//   OUT/manifest.csv    one line per shape: id, file, parent, root, round, outcome, energy before
//                       and after projection, α, predicted energy, eigenvalues λ_0…, code z_0…
//   OUT/attempts.csv    one line per explored seed, accepted or not (acceptance, timings)
//   OUT/checkpoints/    round_RR.vae: the model trained at the end of round RR (0: landmarks)
//   OUT/model.vae       the final model; OUT/codes.csv its codes of every shape
//   OUT/map.txt, OUT/landmarks-highres/, OUT/shapes-highres/   when the input was decimated
//   OUT/loop-shapes/    augment.orientations = output: the loop's copy (as projected) of every
//                       new shape, which the VAE trains on and exploration starts from
//   OUT/state.json      phase and round; OUT/log.txt the progress lines
//
// Round 0 trains the VAE on the landmarks. Round r ≥ 1 explores every shape of the set as it was
// when the round began (ExploreSeed, with a generator seeded by (seed, round, shape id) and MMR
// against that set), commits results in seed order, then retrains warm-started from round r−1's
// checkpoint. The run stops at the target size (mid-round) or after max_rounds, then trains once
// more on the final set (augment.final_training). Every phase reads its inputs from the folder and
// each shape is written (atomically) before its manifest line, so a run killed at any moment and
// resumed produces the same files as an uninterrupted one, losing at most the seed in progress (or
// the training of the round in progress, which restarts from the previous checkpoint).
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "augment/run_config.h"
#include "common/comm.h"
#include "common/status.h"
#include "io/dataset.h"

namespace glass {

struct AugmentCallbacks {
  // Progress lines (rounds, seeds, set size, acceptance, energies, ETA); also appended to log.txt.
  std::function<void(const std::string& line)> on_message;
  // After each new shape is committed (file and manifest line written): its id.
  std::function<void(int id)> on_shape;
  // Polled between seeds and training steps (e.g. set by SIGINT): the run stops cleanly.
  const std::atomic<bool>* stop = nullptr;
};

struct AugmentSummary {
  int shapes = 0;  // in the set, landmarks included
  int landmarks = 0;
  int rounds = 0;     // exploration rounds run
  int accepted = 0;   // over the exploration rounds
  int rejected = 0;   // projection rejected or failed
  bool done = false;  // the run finished (state "done")
  bool reached_target = false;
  bool interrupted = false;  // stopped by the stop flag; resume continues
  double seconds = 0.0;      // this invocation
};

// Creates the run folder `out` for `data` (its poses are the landmarks; `source` names the data
// in config.json) and validates everything before any work: the config, the target (≥ the
// landmark count), the working resolution (decimation happens here, at most `vertices`). An
// existing folder: a finished or unfinished glass run is replaced only with `force`; any other
// non-empty folder is an error. With augment.symmetry = mirror the mirror images of the poses
// (augment/symmetry.h) are landmarks L…2L−1, listed in landmarks.txt as "mirror of FILE", and
// log.txt starts with the symmetry map's residuals.
Status CreateAugmentRun(const std::string& out, const Dataset& data, const std::string& source,
                        const RunConfig& config, bool force);

// Runs or resumes the run in `out` until it is done, stopped or failed. threads ≥ 0 overrides
// augment.threads for this invocation (results do not depend on it).
//
// comm (optional, issue 18): every rank of an MPI job calls this with the same arguments. Rank 0
// owns the folder and does everything a single process does, in the same order; it hands each
// training and exploration to the others (the set, the model, the options travel in the
// message): exploration seeds are spread over the ranks (the round's p-th seed on rank p mod N)
// and committed in the round's order (augment.seed_order), so the folder is byte-identical for
// every N (the timing columns of attempts.csv aside); training is data-parallel
// (TrainOptions::micro_batches). Only rank 0 reads or writes `out` and uses `callbacks`; the others
// return an empty summary when rank 0 releases them.
Result<AugmentSummary> RunAugmentation(const std::string& out, const AugmentCallbacks& callbacks,
                                       int threads = -1, const Comm* comm = nullptr);

// Turns augment.high_res on for the run in `out` (its input must have been decimated); a finished
// run re-enters its final phase, so the next RunAugmentation transfers every shape (and writes
// the same model.vae and codes.csv again).
Status RequestHighResTransfer(const std::string& out);

// Raises augment.target of the run in `out` to `target`, so that the next RunAugmentation grows
// it to the same set, manifest, attempts and model as a run started with `target`: a run that
// has not finished just gets the new target; a finished one (ended by its target) re-enters the
// exploration of its last round at the seed where it stopped, its final outputs (the final
// training's checkpoint, model.vae, codes.csv, shapes.npz) removed. Errors: a target not above
// the current one, a run that ended at max_rounds below its target, or a pruned checkpoint of
// the round to re-explore (keep_checkpoints 1). Safe to repeat after a kill.
Status GrowAugmentRun(const std::string& out, int target);

// True when `out` holds a glass augment run (state.json present).
bool IsAugmentRun(const std::string& out);

}  // namespace glass
