// Options of the GLASS VAE and of its training (paper Sec. 3.2), torch-free so that the public API
// (vae/shape_vae.h) and the config files can name them. Every field is a config key: section "vae"
// for VaeOptions, "train" for TrainOptions.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "io/config.h"
#include "solvers/geometry.h"

namespace glass {

enum class VaeArchitecture {
  kFlat,      // FC on the flattened 3N coordinates (the cheap default for a fixed topology)
  kPointMlp,  // the authors' encoder: shared per-point MLP 3→256→512→K (BN, ReLU), max-pool, FC
};

// Config names of the architectures.
inline const EnumNames<VaeArchitecture>& ArchitectureNames() {
  static const EnumNames<VaeArchitecture> names = {{"flat", VaeArchitecture::kFlat},
                                                   {"point-mlp", VaeArchitecture::kPointMlp}};
  return names;
}

struct VaeOptions {
  int64_t num_vertices = 0;  // N (from the data, not a config key)
  int64_t latent_dim = 32;   // K
  VaeArchitecture architecture = VaeArchitecture::kFlat;
  std::vector<int64_t> encoder_hidden = {512, 256};  // kFlat encoder widths
  std::vector<int64_t> point_hidden = {256, 512};    // kPointMlp shared per-point MLP widths
  std::vector<int64_t> decoder_hidden = {512, 1024};  // decoder K → … → 3N (ReLU, linear output)
  // The authors' L2 normalisation of codes onto the unit sphere before decoding. Off: on the
  // sphere the batch covariance has trace 1 and can never reach the identity target (README).
  bool normalize_codes = false;

  template <class V>
  void VisitFields(V& v) {
    v.Field("latent_dim", latent_dim, "K, the code size");
    v.Enum("architecture", architecture, ArchitectureNames(), "encoder");
    v.Field("encoder_hidden", encoder_hidden, "flat encoder widths");
    v.Field("point_hidden", point_hidden, "point-MLP encoder widths");
    v.Field("decoder_hidden", decoder_hidden, "decoder widths");
    v.Field("normalize_codes", normalize_codes, "unit-sphere codes (authors)");
  }
  // Error naming the bad field, before any tensor exists: N ≥ 3 (0 = not known yet: the size
  // check waits), 1 ≤ K ≤ kMaxLatent, widths in [1, kMaxWidth], a non-empty flat encoder and
  // decoder, and at most kMaxParameters weights.
  Status Validate() const;
  // Weights and biases of the model these options build for N vertices.
  double ParameterCount() const;

  static constexpr int64_t kMaxLatent = 1024;
  static constexpr int64_t kMaxWidth = 1 << 16;
  // 2.5·10^8 weights: 4 GB of float32 weights, gradients and two Adam moments, a sixth of this
  // machine's memory (the paper's model at 1000 vertices has 4.8·10^6).
  static constexpr double kMaxParameters = 2.5e8;
};

enum class EnergyPenalty {
  kTrace,  // Σ λ_i = tr(H̄): GLASS's "L2" ARAPReg (default)
  kPower,  // Σ max(λ_i, 0)^p with p = energy_exponent (the authors' code uses p = 2)
};

struct TrainOptions {
  int epochs = 300;              // upper bound; early stopping may end sooner
  int batch_size = 16;           // shapes per Adam step (the last batch of an epoch may be smaller)
  double learning_rate = 1e-3;   // Adam
  double gaussian_weight = 1.0;  // weight of the batch moment loss (mean → 0, covariance → I)
  // σ: weight of ARAPReg on the RELATIVE energy E(·|X)/Σw‖e‖² (scale- and resolution-free), so
  // one value serves every mesh. 0 trains a vanilla VAE.
  double sigma = 1e-3;
  // LIMP-ARAP baseline (paper Sec. 4, iv): weight of LimpArapLoss (vae/losses.h), the relative
  // ARAP energy of a decoded random point between two codes of the batch against both endpoints'
  // decodes. 0 (default) = off; GLASS itself does not use it.
  double limp_weight = 0.0;
  EnergyPenalty energy_penalty = EnergyPenalty::kTrace;
  double energy_exponent = 2.0;  // p for kPower
  // Shapes of each batch whose latent Hessian enters ARAPReg (a random subset, seeded); 0 = all.
  // With the exact Jacobian (energy_probes 0) each costs K decoder columns; 4 was its default.
  int energy_samples = 0;
  // Latent directions per shape with which ARAPReg's trace is estimated (ArapRegProbeLoss: P
  // decoder-JVP columns instead of the Jacobian's K, unbiased); 0 = the exact Jacobian
  // (ArapRegLoss). Only for energy_penalty trace. 4 on all 16 shapes of a batch: gradient noise
  // close to the former exact-on-4-shapes default's at 3/4 of its step time (README, "VAE
  // training").
  int energy_probes = 4;
  // ARAPReg on every energy_every-th step only (1 = every step): the other speed knob (README).
  int energy_every = 1;
  // Early stopping: stop when the epoch's reconstruction loss has not improved by a factor
  // (1 − min_improvement) for `patience` epochs; 0 disables.
  int patience = 100;
  double min_improvement = 1e-3;
  // A plateau that may not end the training (TrainCallbacks::may_stop_early says no: the final
  // training waiting for the landmarks) multiplies the learning rate by this and restarts the
  // patience, as torch's ReduceLROnPlateau does; 1 = keep the rate and train on.
  double plateau_decay = 1.0;
  // After this many such decays a held-off plateau ends the training all the same: the rate is
  // then plateau_decay^max_rate_decays of its start (0.5¹⁰ ≈ 1e-3) and, measured on Cats-5's
  // final training, the reconstruction stops moving after about 9 halvings (README,
  // "Augmentation").
  int max_rate_decays = 10;
  // Each held-off plateau also multiplies by this the reconstruction weight of the anchors that
  // held it off (TrainCallbacks::anchors_behind; up to batch_size each): a weight on the
  // constraint's violated terms, as a penalty method raises its multiplier. The weight counts
  // the anchor's row as that many copies in the reconstruction mean without adding rows to the
  // batch: copied rows also entered the batch moments and ARAPReg, and on the tentacle with
  // chains they left 4 of 5 landmarks behind round 0 (README, "Augmentation"). 1 = off.
  int anchor_boost = 1;
  // The first `anchors` shapes of the training set (an augmented set's landmarks) join every
  // batch: min(anchors, batch_size/2) of them per batch (cycling through them when there are
  // more), the rest of the batch from the others, an epoch being one pass over the others. The
  // landmarks are the only real data of an augmented set; without anchoring, its near-copies
  // outvote them (README, "Augmentation"). 0 = plain shuffling; ignored when anchors ≥ #shapes.
  int anchors = 0;
  int64_t seed = 0;  // torch and shuffling; runs with one seed are identical on CPU
  int threads = 0;   // torch intra-op threads; 0 = the cores available
  // Data-parallel training (issue 18): each batch is split into this many fixed shards (rows
  // m·B/S … (m+1)·B/S), the ranks of an MPI job take shards m ≡ rank (mod ranks), and the shards'
  // gradients are summed exactly (fixed point, integer sums), so the weights depend on this
  // number and never on the rank count. 0 = one shard per rank (1 in a single process: the
  // unsharded step, bit for bit; N ranks then train like a single process with N shards).
  int micro_batches = 0;
  std::string device = "cpu";  // "cpu" or "cuda" (needs a CUDA build of LibTorch)
  int checkpoint_every = 10;   // epochs between checkpoint writes (and at the end)
  WeightType arap_weights = WeightType::kCotangentClamped;  // edge weights of ARAPReg's Hessian

  template <class V>
  void VisitFields(V& v) {
    v.Field("epochs", epochs, "maximum epochs");
    v.Field("batch_size", batch_size, "shapes per step");
    v.Field("learning_rate", learning_rate, "Adam step size");
    v.Field("gaussian_weight", gaussian_weight, "batch moment loss weight");
    v.Field("sigma", sigma, "ARAPReg weight on the relative energy");
    v.Field("limp_weight", limp_weight, "LIMP-ARAP segment energy weight (baseline)");
    v.Enum("energy_penalty", energy_penalty,
           EnumNames<EnergyPenalty>{{"trace", EnergyPenalty::kTrace},
                                    {"power", EnergyPenalty::kPower}},
           "trace = sum of eigenvalues; power = sum of eigenvalues^p");
    v.Field("energy_exponent", energy_exponent, "p of the power penalty");
    v.Field("energy_samples", energy_samples, "shapes per batch in ARAPReg (0 = all)");
    v.Field("energy_probes", energy_probes, "probe directions per shape in ARAPReg (0 = exact)");
    v.Field("energy_every", energy_every, "ARAPReg on every n-th step");
    v.Field("patience", patience, "early stopping patience in epochs (0 = off)");
    v.Field("min_improvement", min_improvement, "relative reconstruction improvement");
    v.Field("plateau_decay", plateau_decay,
            "learning-rate factor on a plateau that may not stop the training (1 = off)");
    v.Field("max_rate_decays", max_rate_decays,
            "plateau_decay steps before a held-off plateau stops the training anyway");
    v.Field("anchors", anchors, "leading shapes in every batch (0 = off)");
    v.Field("anchor_boost", anchor_boost,
            "reconstruction-weight factor per held-off plateau for the anchors behind (1 = off)");
    v.Field("seed", seed, "random seed");
    v.Field("threads", threads, "torch threads (0 = all cores)");
    v.Field("micro_batches", micro_batches,
            "fixed batch shards summed exactly; results depend on it, not on MPI ranks (0 = one "
            "per rank)");
    v.Field("device", device, "cpu or cuda");
    v.Field("checkpoint_every", checkpoint_every, "epochs between checkpoints");
    v.Enum("arap_weights", arap_weights, WeightTypeNames(), "ARAPReg edge weights");
  }
  Status Validate() const;
};

// How an epoch over `shapes` shapes splits into batches under o.anchors (see anchors).
struct BatchSplit {
  int64_t anchors = 0;    // shapes 0..anchors−1 join every batch (0: plain shuffling)
  int64_t per_batch = 0;  // anchors in each batch
  int64_t others = 0;     // the remaining shapes, one pass of them per epoch
  int64_t take = 0;       // of those per batch
  int64_t steps() const { return (others + take - 1) / take; }
};
inline BatchSplit SplitBatches(int64_t shapes, const TrainOptions& o) {
  BatchSplit b;
  b.anchors = o.anchors > 0 && o.anchors < shapes ? o.anchors : 0;
  b.per_batch = std::min<int64_t>(b.anchors, std::max(1, o.batch_size / 2));
  b.others = shapes - b.anchors;
  b.take = o.batch_size - b.per_batch;
  return b;
}
// Adam steps of one epoch over `shapes` shapes with o's batch size and anchors.
inline int64_t StepsPerEpoch(int64_t shapes, const TrainOptions& o) {
  return SplitBatches(shapes, o).steps();
}

struct EpochReport {
  int epoch = 0;                // 1-based
  int epochs = 0;               // the planned maximum
  double reconstruction = 0.0;  // means over the epoch's steps
  double gaussian = 0.0;
  double energy = 0.0;  // ARAPReg penalty (before σ)
  double limp = 0.0;    // LIMP-ARAP loss (before limp_weight), 0 when off
  double total = 0.0;
  double seconds = 0.0;        // this epoch
  double eta_seconds = 0.0;    // to the planned maximum at the mean pace so far
  double learning_rate = 0.0;  // Adam's rate in this epoch (TrainOptions::plateau_decay)
};

struct TrainSummary {
  int epochs_run = 0;
  bool early_stopped = false;  // the reconstruction plateaued (TrainOptions::patience)
  bool interrupted = false;    // on_epoch returned false or the stop flag was raised
  int rate_decays = 0;         // held-off plateaus that lowered the rate or boosted anchors
  // Reconstruction weight of each anchor at the end (TrainOptions::anchor_boost; empty: no
  // anchors).
  std::vector<int64_t> anchor_weights;
  EpochReport last;  // the last completed epoch
  double seconds = 0.0;
};

}  // namespace glass
