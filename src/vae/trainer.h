// Training of the GLASS VAE (paper Sec. 3.2): Adam on reconstruction + gaussian_weight · batch
// moments + σ · ARAPReg, with early stopping on the reconstruction plateau, progress per epoch,
// periodic checkpoints and a clean stop on NaN/Inf. Torch-level; the torch-free entry point is
// ShapeVae::Train (vae/shape_vae.h).
#pragma once

#include <torch/torch.h>

#include <atomic>
#include <functional>
#include <random>

#include "common/comm.h"
#include "common/mesh.h"
#include "common/status.h"
#include "vae/adam.h"
#include "vae/arap_hessian_torch.h"
#include "vae/model.h"
#include "vae/options.h"

namespace glass {

struct TrainCallbacks {
  // After every epoch; returning false stops training (interrupted) after that epoch.
  std::function<bool(const EpochReport&)> on_epoch;
  // Persists the model as of completed epoch `epoch`: every checkpoint_every epochs, at the end,
  // and, after a NaN, once more with the restored weights of the last good epoch.
  std::function<Status(int epoch)> on_checkpoint;
  // Polled before every step (e.g. set by a SIGINT handler): stops after restoring the weights
  // of the last completed epoch.
  const std::atomic<bool>* stop = nullptr;
  // Optional: early stopping (TrainOptions::patience) fires only once this returns true, asked
  // after the first epoch at which the patience has run out and after every epoch from then on
  // (e.g. an augmentation's final training holding off until its landmarks reconstruct as well
  // as under the round-0 model; TrainOptions::plateau_decay lowers the rate meanwhile).
  std::function<bool()> may_stop_early;
  // Optional, with may_stop_early: the anchors (indices < TrainOptions::anchors) that held the
  // last plateau off, asked on each held-off plateau; TrainOptions::anchor_boost multiplies
  // their copies per batch.
  std::function<std::vector<int64_t>()> anchors_behind;
  // The ranks of a data-parallel job (issue 18; null: this process alone). Every rank calls
  // TrainVae with the same model, shapes and options; each computes the gradients of its shards
  // (TrainOptions::micro_batches), and all apply the same summed step. Rank 0's callbacks decide
  // (early stop, interruption) for all: the other ranks pass none.
  const Comm* comm = nullptr;
};

// One Adam step's loss values.
struct StepLosses {
  double reconstruction = 0, gaussian = 0, energy = 0, limp = 0, total = 0;
  const char* non_finite = nullptr;  // the first term that is NaN/Inf (the step was not applied)
  bool stop = false;                 // some rank's stop flag was raised (sharded steps)
  // Sharded steps: seconds in the fixed-point conversions of the gradient (to integers and
  // back) and in its integer all-reduce (bench_mpi's cost split).
  double seconds_fixed_point = 0, seconds_allreduce = 0;
};

// The optimiser state and loss of training: one Step per mini-batch. Train below drives it.
class VaeStepper {
 public:
  // vae already on its device; F the faces; options validated by the caller. The step's noise
  // (codes, probes, LIMP pairs) comes from the stepper's own generator seeded with
  // options.seed, never from torch's global one (CPU; on CUDA torch's global generator).
  VaeStepper(Vae vae, const MatrixX3i& F, const TrainOptions& options, WeightType weights);
  // One Adam step on x (B, N, 3) (on the model's device and dtype); `rng` picks the ARAPReg
  // subset. `row_weights` (B, the model's dtype and device; undefined: all 1) weighs each row's
  // reconstruction term (ReconstructionLoss with weights), the other terms unchanged. A
  // non-finite loss leaves the weights unchanged.
  StepLosses Step(const torch::Tensor& x, std::mt19937* rng,
                  const torch::Tensor& row_weights = torch::Tensor());
  // The same step from `shards` fixed shards of x, of which this rank (of comm) computes those
  // m ≡ rank (mod size), their gradients and loss terms summed exactly over every rank in shard
  // order: the result depends on x, rng, shards and the weights only — the same on every rank
  // and for every rank count. The batch moments of GaussianMomentLoss are the whole batch's
  // (exchanged before the decode). `stop` (this rank's flag) is shared. Errors: a collective's.
  Result<StepLosses> StepSharded(const torch::Tensor& x, std::mt19937* rng, const Comm& comm,
                                 int shards, bool stop,
                                 const torch::Tensor& row_weights = torch::Tensor());
  // Adam's step size (starts at options.learning_rate).
  double learning_rate() const { return adam_.learning_rate(); }
  void set_learning_rate(double lr) { adam_.set_learning_rate(lr); }

 private:
  Vae vae_;
  TrainOptions o_;
  TorchArapHessian hessian_;
  FusedAdam adam_;
  c10::optional<at::Generator> gen_;  // CPU: seeded with options.seed; CUDA: none (global)
  int64_t step_ = 0;
};

// Trains `vae` in place on `shapes` (S, N, 3) normalised poses (moved to options.device) with
// faces F, on options.threads threads of the calling thread (ScopedThreads). A NaN/Inf loss
// restores the last completed epoch's weights, checkpoints them and returns kNumericalError naming
// the term, the epoch and the step.
Result<TrainSummary> TrainVae(Vae& vae, const torch::Tensor& shapes, const MatrixX3i& F,
                              const TrainOptions& options, const TrainCallbacks& callbacks = {});

// "cpu" or "cuda[:i]"; an error when CUDA is asked for but this LibTorch has none.
Result<torch::Device> ParseDevice(const std::string& name);

// For an application's main (process-wide): torch's default intra-op threads (0 = the cores
// available) and ConfigureProcess(blas_threads). Library calls use ScopedThreads instead.
void SetTorchThreads(int threads, int blas_threads = 0);

}  // namespace glass
