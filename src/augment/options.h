// Options of the GLASS augmentation loop (paper Algorithm 1 and Sec. 3.3), torch-free. Every field
// is a key of the config file's "augment" section.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "augment/orientation.h"
#include "augment/symmetry.h"
#include "common/status.h"
#include "io/config.h"
#include "solvers/projection.h"

namespace glass {

enum class CandidateMode {
  // W + D(l + αd) − D(l): the decoded step applied to the seed itself, so the decoder's
  // reconstruction error E(D(l) | W) (≈ 0.1–0.2 relative, README) cancels and the candidate's
  // energy w.r.t. W is the step's own energy.
  kResidual,
  kDecoded,  // D(l + αd), as in the paper and the authors' code
};

inline const EnumNames<CandidateMode>& CandidateModeNames() {
  static const EnumNames<CandidateMode> names = {{"residual", CandidateMode::kResidual},
                                                 {"decoded", CandidateMode::kDecoded}};
  return names;
}

// Which latent directions a seed explores (step (i)).
enum class DirectionMode {
  // The k smallest eigenpairs of the latent Hessian H̄ = JᵀHJ (the paper): they favour directions
  // where the decoder barely moves (small J) as much as truly soft deformations.
  kHessian,
  // The k smallest generalised eigenpairs H̄u = λGu, G = JᵀJ/#V the pullback of the shape metric:
  // the least energy per unit of shape displacement, so a step of a given energy moves the shape
  // as far as any latent direction can.
  kMetric,
};

inline const EnumNames<DirectionMode>& DirectionModeNames() {
  static const EnumNames<DirectionMode> names = {{"hessian", DirectionMode::kHessian},
                                                 {"metric", DirectionMode::kMetric}};
  return names;
}

// How a step's length α is chosen.
enum class StepRule {
  // α = sqrt(2δ / Σβ̂²λ) from the quadratic model (the paper), capped at alpha_max, then halved
  // while the realised energy exceeds max_step_energy.
  kQuadratic,
  // The largest α ≤ alpha_max whose realised candidate energy E_rel(w | W) is ≤ step_energy,
  // by doubling from the quadratic guess and bisection: the step spends its energy budget.
  kEnergy,
};

inline const EnumNames<StepRule>& StepRuleNames() {
  static const EnumNames<StepRule> names = {{"quadratic", StepRule::kQuadratic},
                                            {"energy", StepRule::kEnergy}};
  return names;
}

// The units of the augment section's energy thresholds (delta, max_step_energy, step_energy,
// tolerance, reject). Manifest and attempt energies are always relative.
enum class ThresholdUnits {
  kRelative,  // glass's relative energy E(·|W)/Σw‖e‖² (resolution-free)
  // The GLASS authors' energy (PaperArapEnergy: mean over vertices of the mean-value one-ring
  // energy at unit diagonal), converted for each seed W by its uniform-strain ratio
  // 1/PaperEnergyScale(W): their published thresholds apply as they are.
  kPaper,
};

inline const EnumNames<ThresholdUnits>& ThresholdUnitsNames() {
  static const EnumNames<ThresholdUnits> names = {{"relative", ThresholdUnits::kRelative},
                                                  {"paper", ThresholdUnits::kPaper}};
  return names;
}

// The order a round visits its seeds in. A round's seeds are explored and committed in this order
// until the set reaches the target, so it decides which seeds the last, truncated round grows
// (issue 14, session 19).
enum class SeedOrder {
  // Ascending id (the default): a truncated round grows only the set's oldest shapes, the
  // landmarks and the shallowest rounds' children.
  kId,
  // The van der Corput (bit-reversal) order of the round's seeds: every prefix is spread evenly
  // over them, so a truncated round grows an even sample of the seeds the whole round would have.
  // Measured at the paper's size: no consistent gain (README, "Seed order").
  kSpread,
};

inline const EnumNames<SeedOrder>& SeedOrderNames() {
  static const EnumNames<SeedOrder> names = {{"id", SeedOrder::kId},
                                             {"spread", SeedOrder::kSpread}};
  return names;
}

// Which of a seed's s candidates joins the set (issue 14, session 22).
enum class CandidateSelection {
  // The paper's: MMR (mmr_gamma) against the set as the round began picks one candidate in the
  // worker, and only it is projected. Every seed of a round is then independent of the others.
  // Every run before session 22.
  kMmr,
  // Every candidate is projected, and at commit (in seed order) the accepted one farthest from
  // the set so far joins, in the coverage metric (NormalizeEach, mean vertex distance to the
  // nearest shape), in the orientation OrientFarthest gives it: greedy farthest-point selection
  // against the growing set, the round's earlier shapes included. s projections per seed. The
  // default.
  kFarthest,
};

inline const EnumNames<CandidateSelection>& CandidateSelectionNames() {
  static const EnumNames<CandidateSelection> names = {{"mmr", CandidateSelection::kMmr},
                                                      {"farthest", CandidateSelection::kFarthest}};
  return names;
}

// The seeds [begin, end) of a round in `order`: a permutation of them.
std::vector<int> RoundSeedOrder(SeedOrder order, int begin, int end);

struct AugmentOptions {
  int target = 2000;  // shapes in the final set, landmarks included
  // Working resolution: inputs with more vertices are decimated to this many (a vertex subset);
  // inputs with at most this many are used as they are.
  int vertices = 1000;
  // The smallest working resolution (and input) accepted: fewer vertices are a toy, not a shape.
  static constexpr int kMinVertices = 20;
  int eigen_directions = 4;  // k: smallest eigenvalues of the latent Hessian explored
  int samples = 3;           // s: candidate steps per seed, MMR keeps one
  static constexpr int kMaxSamples = 1000;
  // δ: second-order energy change of a step, on the relative energy E(·|D(l))/Σw‖e‖². The paper's
  // 1e-3 gives candidates far above the reject threshold; 5e-6 was measured to accept all
  // candidates at energies ~30τ with the largest moves (README, "Choosing δ").
  double delta = 5e-6;
  double alpha_max = 2.0;                                   // cap on the latent step length α
  CandidateMode candidates = CandidateMode::kResidual;      // how a step becomes a candidate shape
  DirectionMode directions = DirectionMode::kMetric;        // which latent directions are explored
  // The decoder Jacobian J behind H̄ = JᵀHJ and G = JᵀJ/#V (step (i)): 0 = the exact local
  // derivative (closed form); ε > 0 = the central secant (D(l + εe_k) − D(l − εe_k)) / 2ε over
  // ±ε latent units, the decoder's slope averaged over that scale (the authors' code takes a
  // finite difference with ε = 0.1). Measured at the paper's size: README, "Secant Jacobian".
  double jacobian_step = 0.0;
  StepRule step_rule = StepRule::kEnergy;                   // how α is chosen
  ThresholdUnits threshold_units = ThresholdUnits::kPaper;  // units of the energy thresholds
  // Energy rule: the realised energy a candidate may reach before projection (3τ: README sweep).
  double step_energy = 3e-4;
  int step_evaluations = 12;  // energy rule: decodes of the α search at most (doubling + bisection)
  // The quadratic model behind α underestimates the energy once the latent Hessian flattens in
  // later rounds (α hits alpha_max, candidates land 10–100× above δ and are rejected: README).
  // A candidate whose relative energy w.r.t. the seed exceeds this has its α halved (up to
  // max_halvings times) before MMR; 0 keeps the paper's rule alone.
  double max_step_energy = 5e-4;
  int max_halvings = 8;
  double mmr_gamma = 0.1;  // γ: weight of similarity to the seed against the set's max
  // Which candidate of a seed joins the set: MMR against the round's starting set (the paper's)
  // or the farthest accepted one from the growing set, measured to cover Cats-5, Lions-5 and
  // Horses-10 1.6–2.9 points further below the landmarks and Horses-3/5 as before (README,
  // "Candidate selection"); the built-in tentacle keeps mmr (commands_augment.cpp).
  CandidateSelection selection = CandidateSelection::kFarthest;
  // Project candidates (step 4); off keeps every finite candidate as it is (the paper's
  // "+perturb" ablations without "+project").
  bool project = true;
  // Projection: the energy w.r.t. the seed after projection, and the level above which a
  // candidate is dropped: the authors' configs' 1e-4 and 1e-3, in their units (threshold_units;
  // ≈ 3–6× more in relative energy at 800–1000 vertices: README, "Energy units").
  double tolerance = 1e-4;
  double reject = 1e-3;
  ProjectionSolver projection_solver = ProjectionSolver::kLocalGlobal;  // measured fastest
  // The orientation an accepted shape joins the set in (augment/orientation.h): as projected
  // (keep, the paper), or of it and its least-squares turns onto each landmark the one farthest
  // from the set, the turned shape also training the VAE and seeding later rounds (landmarks) or
  // only written to the set, the loop keeping the shape as projected (output). A turn leaves its
  // energy unchanged (ARAP ignores rotations). landmarks covers four of the five paper-size
  // splits of ../shared/data best, output Horses-10 (README, "Orientations"); the built-in
  // tentacle, whose poses share one fixed base, keeps (commands_augment.cpp).
  OrientationMode orientations = OrientationMode::kLandmarks;
  // Mirror images (augment/symmetry.h): mirror adds each landmark's mirror image, its left and
  // right sides exchanged across the template's symmetry plane, as one more landmark when the run
  // is created, for subjects the user knows to be bilaterally symmetric (animals, people, faces);
  // none keeps the landmarks as given (the paper). mirror covers every paper-size split of
  // ../shared/data better (README, "Mirror images").
  SymmetryMode symmetry = SymmetryMode::kNone;
  // The order a round's seeds are explored and committed in (it matters in the last round, cut at
  // the target): id grows the set's oldest shapes there, spread an even sample of it (README,
  // "Seed order": spread covers no better over the five paper-size splits).
  SeedOrder seed_order = SeedOrder::kId;
  // Exploration rounds at most; the run ends there even below target (with chain_steps c > 1 the
  // target takes about c·log(T/L)/log(1 + c) rounds: raise it, e.g. 60).
  int max_rounds = 15;
  // Exploration rounds per training (c). Round r ≥ 1 with (r − 1) mod c = 0 explores every shape
  // of the set; the c − 1 rounds after it explore only the shapes the round before them added,
  // with the same model (no training in between), and the model is retrained after every c-th
  // round. A chain then gains c steps per training: after R rounds the set is ≈ L(1 + c)^(R/c)
  // shapes at depth R, against L·2^R at depth R for c = 1 (the paper's one step per seed and
  // round), so a target is reached deeper (README, "Chains"). 1 = the paper's loop (default): 8
  // covers Horses-3/5 2–6% better at 2000 shapes but Horses-10 17% worse (README sweep).
  int chain_steps = 1;
  static constexpr int kMaxChainSteps = 64;
  // Epochs of the first training (landmarks only); later rounds use train.epochs.
  int first_epochs = 1000;
  // Cap on Adam steps per later round (0 = none): round r ≥ 1 trains min(train.epochs,
  // ⌈max_round_steps / steps per epoch⌉) epochs, so late rounds on thousands of shapes stay
  // bounded (the time target of the README's table). Round 0 runs first_epochs uncapped.
  int max_round_steps = 600;
  // Rounds r ≥ 1 and the final training put the landmarks in every batch (train.anchors = L):
  // the landmarks are the set's only real shapes (README: the final model's reconstruction).
  bool anchor_landmarks = true;
  bool final_training = true;  // retrain once on the final set (model.vae, codes.csv)
  // The final training runs to convergence: up to final_epochs (0 = train.epochs) epochs, not
  // capped by max_round_steps, stopping once the reconstruction has not improved for
  // final_patience epochs (a final epoch is the whole set: 125 steps at 2000 shapes).
  int final_epochs = 0;
  int final_patience = 10;
  // While final_until_landmarks holds the final training off, each plateau multiplies its
  // learning rate by this (train.plateau_decay): at a fixed rate Adam's noise floor kept the
  // landmarks behind round 0's until the epoch cap (README, "Augmentation"). 1 = a fixed rate.
  double final_plateau_decay = 0.5;
  // ... and multiplies by this the reconstruction weight of the landmarks still behind round
  // 0's (train.anchor_boost, up to train.batch_size): the rate decay alone left Cats-5's
  // landmarks behind (README, "Augmentation"). 1 = off.
  int final_landmark_boost = 2;
  // The final training's early stop waits until every landmark reconstructs at least as well as
  // under the round-0 model (checked once the patience has run out; final_epochs still bounds it).
  bool final_until_landmarks = true;
  // Round checkpoints (checkpoints/round_RR.vae, 21 MB each at 1000 vertices) kept: the last
  // keep_checkpoints of them and round 0's (the final training's reference); 0 keeps all.
  // Resume needs only the last (and round 0's); growing a finished run (--resume --target) also
  // the one before the final training's, hence 2: the fewest that keep both possible.
  int keep_checkpoints = 2;
  bool npz = false;       // also write OUT/shapes.npz (every shape, working resolution) at the end
  bool high_res = false;  // transfer every shape back to the input resolution at the end
  int64_t seed = 0;       // every random choice of the run (exploration and training)
  int threads = 0;        // exploration workers and torch threads; 0 = the cores available

  template <class V>
  void VisitFields(V& v) {
    v.Field("target", target, "shapes in the final set (landmarks included)");
    v.Field("vertices", vertices, "working resolution (decimate inputs above it)");
    v.Field("eigen_directions", eigen_directions, "k smallest latent Hessian eigenvalues");
    v.Field("samples", samples, "s candidates per seed");
    v.Field("delta", delta, "second-order energy change of a step (relative energy)");
    v.Field("alpha_max", alpha_max, "cap on the latent step length");
    v.Enum("candidates", candidates, CandidateModeNames(),
           "residual = W + D(l+ad) - D(l); decoded = D(l+ad) (paper)");
    v.Enum("directions", directions, DirectionModeNames(),
           "hessian = smallest eigenpairs of JtHJ (paper); metric = least energy per shape move");
    v.Field("jacobian_step", jacobian_step,
            "decoder Jacobian: 0 = exact; e > 0 = central secant over +-e latent units");
    v.Enum("step_rule", step_rule, StepRuleNames(),
           "quadratic = alpha from delta (paper); energy = largest alpha within step_energy");
    v.Enum("threshold_units", threshold_units, ThresholdUnitsNames(),
           "units of delta/step_energy/tolerance/reject: relative or paper (the authors')");
    v.Field("step_energy", step_energy, "energy rule: realised candidate energy budget");
    v.Field("step_evaluations", step_evaluations, "energy rule: alpha-search decodes at most");
    v.Field("max_step_energy", max_step_energy, "halve steps above this energy (0 = off)");
    v.Field("max_halvings", max_halvings, "halvings of a step at most");
    v.Field("mmr_gamma", mmr_gamma, "MMR weight of similarity to the seed");
    v.Enum("selection", selection, CandidateSelectionNames(),
           "which candidate joins: mmr = MMR against the round's starting set (paper); farthest = "
           "every candidate projected, the accepted one farthest from the growing set");
    v.Field("project", project, "project candidates (off: keep them as they are)");
    v.Field("tolerance", tolerance, "projection tolerance (relative energy)");
    v.Field("reject", reject, "reject candidates above this relative energy");
    v.Enum("projection_solver", projection_solver, ProjectionSolverNames(),
           "local-global | newton | ceres");
    v.Enum("orientations", orientations, OrientationModeNames(),
           "keep = as projected (paper); landmarks = or turned onto a landmark, farthest from the "
           "set; output = turned so in the set written only, the loop keeps them as projected");
    v.Enum("symmetry", symmetry, SymmetryModeNames(),
           "none = the landmarks as given (paper); mirror = and each one's mirror image (a "
           "bilaterally symmetric subject)");
    v.Enum("seed_order", seed_order, SeedOrderNames(),
           "order of a round's seeds: id = oldest first; spread = an even sample first (the round "
           "cut at the target grows one)");
    v.Field("max_rounds", max_rounds, "exploration rounds at most");
    v.Field("chain_steps", chain_steps,
            "rounds per training: later ones explore only the shapes the round before added");
    v.Field("first_epochs", first_epochs, "epochs of the first training");
    v.Field("max_round_steps", max_round_steps, "Adam steps per round at most (0 = no cap)");
    v.Field("anchor_landmarks", anchor_landmarks, "landmarks in every batch after round 0");
    v.Field("final_training", final_training, "retrain on the final set");
    v.Field("final_epochs", final_epochs,
            "epochs of the final training at most (0 = train.epochs)");
    v.Field("final_patience", final_patience, "final training: early-stopping patience in epochs");
    v.Field("final_plateau_decay", final_plateau_decay,
            "final training: learning-rate factor per plateau while the landmarks hold it off");
    v.Field("final_landmark_boost", final_landmark_boost,
            "reconstruction-weight factor per held-off plateau for the landmarks behind (1 = off)");
    v.Field("final_until_landmarks", final_until_landmarks,
            "final training: no early stop before the landmarks beat round 0's reconstruction");
    v.Field("keep_checkpoints", keep_checkpoints,
            "round checkpoints kept, the last ones and round 0's (0 = all)");
    v.Field("npz", npz, "also write OUT/shapes.npz, every shape as one numpy archive");
    v.Field("high_res", high_res, "transfer shapes to the input resolution at the end");
    v.Field("seed", seed, "random seed of the run");
    v.Field("threads", threads, "workers and torch threads (0 = all cores)");
  }
  // Error naming the bad field.
  Status Validate() const;

  // chain_steps: round r ≥ 1 explores with the model trained after round ModelRound(r); it is a
  // whole-set round when FirstPass(r), else it explores the shapes round r − 1 added; a training
  // follows it when TrainsAfter(r). With chain_steps 1: every round, with round r − 1's model.
  int ModelRound(int r) const { return (r - 1) / chain_steps * chain_steps; }
  bool FirstPass(int r) const { return (r - 1) % chain_steps == 0; }
  bool TrainsAfter(int r) const { return r % chain_steps == 0; }
};

}  // namespace glass
