// glass compare: every method of the paper's Tables 1 and 2 and its ablation study trained on one
// split (landmarks + holdout) and evaluated with the same metrics, as a resumable job over an
// output folder:
//
//   OUT/compare.json          options and the split's sources ("compare", "hmc", vae/train/augment)
//   OUT/landmarks/, holdout/  the split at working resolution (NNNNNN.obj); OUT/map.txt if
//   decimated OUT/methods/NAME/         per method: model.vae (VAE methods), run/ (a glass augment
//   run for
//                             GLASS and the perturbation ablations), metrics.json when it is done
//   OUT/metrics.csv           every metric of every finished method, raw and ÷ Vanilla VAE
//   OUT/tables.md             Table 1 (generation), Table 2 (interpolation), extrapolation and
//                             ablation tables, normalised to Vanilla VAE as in the paper
//   OUT/log.txt               the progress lines
//
// A method is done when its metrics.json exists; an interrupted compare resumes at the first
// method that is not (a GLASS run resumes inside its own folder, a VAE retrains from scratch).
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "augment/run_config.h"
#include "common/comm.h"
#include "common/status.h"
#include "eval/mcmc.h"
#include "eval/metrics.h"
#include "io/config.h"
#include "io/dataset.h"

namespace glass {

enum class CompareMethod {
  kLandmarks,  // the landmarks themselves as the generated set: the "do nothing" control
  // The holdout itself as the generated set: what a generator that found the true unseen poses
  // exactly would score (coverage 0; its smoothness the truth's, a reference for every method's).
  kHoldout,
  kVanilla,         // VAE on the landmarks, σ = 0 (Table 1/2 col. 1; ablation 1)
  kInterp,          // + linear interpolants of all landmark pairs
  kInterpEnergy,    // + interpolants minimising their endpoint ARAP energies
  kLimp,            // LIMP-ARAP: σ = 0 plus the segment energy loss (train.limp_weight)
  kDeepMcmc,        // the vanilla VAE sampled by latent HMC on the energy
  kArapInterp,      // + ARAP shape interpolation (Alexa et al. 2000)
  kGlass,           // GLASS: σ·ARAPReg, perturbation, projection (ablation 6)
  kDeform,          // ablation 2: + L_deform (σ·ARAPReg), no augmentation
  kPerturb,         // ablation 3: perturbation without L_deform or projection
  kDeformPerturb,   // ablation 4: L_deform + perturbation, no projection
  kPerturbProject,  // ablation 5: perturbation + projection without L_deform
};
// landmarks, holdout, vanilla, interp, interp-energy, limp, deep-mcmc, arap-interp, glass, deform,
// perturb, deform-perturb, perturb-project.
const EnumNames<CompareMethod>& CompareMethodNames();

struct CompareOptions {
  std::string name;     // the split's label in the tables (default: the landmarks' folder name)
  std::string methods;  // comma-separated CompareMethodNames; empty = all thirteen
  int vertices = 1000;  // working resolution: larger landmarks are decimated, the holdout mapped
  // Shapes each augmenting method brings the set to, landmarks included (the interpolation
  // baselines' count and GLASS's augment.target alike); 0 = augment.target.
  int target = 0;
  // Adam steps of every VAE trained from scratch on an augmented set (+Interp., +Interp.+Energy,
  // +ARAP SI); the landmark-only VAEs (vanilla, L_deform, LIMP) train augment.first_epochs epochs,
  // as GLASS's round 0 does.
  int augmented_steps = 3000;
  // train.limp_weight of LIMP-ARAP. Measured on 5 horses (README): 1 collapses the decoder
  // (inter-frame std 5e-7), 0.1 leaves ARAP 2.6 on the paths; 0.01 keeps the reconstruction.
  double limp_weight = 0.01;
  int samples = 2000;  // decodes of each VAE method's generated set (and HMC codes)
  double scale = 0.1;  // z ~ N(0, scale² I) for those decodes (the authors' choice)
  int threads = 0;     // coverage and augment workers (0 = all cores); results do not depend on it
  // How the coverages and novelties compare poses (eval/metrics.h): kNone is the paper's metric;
  // kRigid, the diagnostic of orientation, labels the split "(rigidly aligned)" in the tables.
  Alignment alignment = Alignment::kNone;
  // Every smoothness's scale (eval/metrics.h): kDiagonal is the paper's metric; kArea, the
  // diagnostic of the poses' extent, labels the split "(smoothness at unit area)".
  SmoothnessScale smoothness_scale = SmoothnessScale::kDiagonal;

  template <class V>
  void VisitFields(V& v) {
    v.Field("name", name, "label of the split in the tables");
    v.Field("methods", methods, "comma-separated methods (empty = all)");
    v.Field("vertices", vertices, "working resolution");
    v.Field("target", target, "set size of the augmenting methods (0 = augment.target)");
    v.Field("augmented_steps", augmented_steps, "Adam steps on augmented sets");
    v.Field("limp_weight", limp_weight, "LIMP-ARAP loss weight");
    v.Field("samples", samples, "decodes per VAE method");
    v.Field("scale", scale, "sampling scale of those decodes");
    v.Field("threads", threads, "worker threads");
    v.Enum("alignment", alignment, AlignmentNames(),
           "poses compared as normalised (none, the paper's metric) or rigidly aligned (rigid)");
    v.Enum("smoothness_scale", smoothness_scale, SmoothnessScaleNames(),
           "each pose at unit diagonal (diagonal, the paper's metric) or unit area (area) for "
           "every smoothness");
  }
  Status Validate() const;
};

// The methods named by `list` (comma-separated; empty = all, in the paper's order); an error
// names an unknown one.
Result<std::vector<CompareMethod>> ParseCompareMethods(const std::string& list);

struct CompareCallbacks {
  std::function<void(const std::string& line)> on_message;  // also appended to log.txt
  const std::atomic<bool>* stop = nullptr;                  // polled between and inside methods
  // The ranks of an MPI job (null: this process alone): the unfinished methods are spread over
  // them (the k-th on rank k mod N), each rank running its own in full as one process would,
  // in OUT/methods/NAME — so OUT must be on a filesystem every rank sees (checked). Rank 0 holds
  // the folder's lock and writes metrics.csv and tables.md; rank k > 0 logs to log-rank-K.txt.
  const Comm* comm = nullptr;
};

struct CompareSummary {
  int methods = 0;  // planned
  int done = 0;     // with metrics.json
  bool interrupted = false;
  double seconds = 0.0;  // this invocation
};

// Creates OUT for `landmarks` (≥ 2 poses) and `holdout` (≥ 1, the same mesh), validating
// everything first: options, config, topology. An existing compare folder is replaced only with
// `force`; any other non-empty folder is an error.
Status CreateCompare(const std::string& out, const Dataset& landmarks,
                     const std::string& landmarks_source, const Dataset& holdout,
                     const std::string& holdout_source, const RunConfig& config,
                     const HmcOptions& hmc, const CompareOptions& options, bool force);

// Runs or resumes every unfinished method of OUT, then rewrites metrics.csv and tables.md.
Result<CompareSummary> RunCompare(const std::string& out, const CompareCallbacks& callbacks);

// True when OUT holds a compare (compare.json present).
bool IsCompare(const std::string& out);

// Markdown tables over several compare folders (one row per split, paper layout, each cell
// normalised to that split's Vanilla VAE; methods not run are "—").
Result<std::string> CompareTables(const std::vector<std::string>& folders);

}  // namespace glass
