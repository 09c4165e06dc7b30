#include "vae/trainer.h"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

#include "common/format.h"
#include "common/process.h"
#include "solvers/geometry.h"
#include "vae/losses.h"
#include "vae/shape_vae.h"

namespace glass {

Status TrainOptions::Validate() const {
  if (epochs < 1) return InvalidArgument("train.epochs must be >= 1");
  if (batch_size < 1) return InvalidArgument("train.batch_size must be >= 1");
  if (anchors < 0) return InvalidArgument("train.anchors must be >= 0");
  if (!(learning_rate > 0) || !std::isfinite(learning_rate))
    return InvalidArgument("train.learning_rate must be > 0 and finite");
  if (epochs > 10000000) return InvalidArgument("train.epochs must be <= 10^7");
  if (batch_size > 65536) return InvalidArgument("train.batch_size must be <= 65536");
  if (!(gaussian_weight >= 0)) return InvalidArgument("train.gaussian_weight must be >= 0");
  if (!(sigma >= 0) || !std::isfinite(sigma)) return InvalidArgument("train.sigma must be >= 0");
  if (!(limp_weight >= 0) || !std::isfinite(limp_weight))
    return InvalidArgument("train.limp_weight must be >= 0");
  if (!(energy_exponent > 0)) return InvalidArgument("train.energy_exponent must be > 0");
  if (energy_samples < 0) return InvalidArgument("train.energy_samples must be >= 0");
  if (energy_probes < 0) return InvalidArgument("train.energy_probes must be >= 0");
  if (energy_probes > 0 && energy_penalty != EnergyPenalty::kTrace)
    return InvalidArgument(
        "train.energy_probes estimates the trace penalty only: use energy_penalty trace or "
        "energy_probes 0");
  if (energy_every < 1) return InvalidArgument("train.energy_every must be >= 1");
  if (patience < 0) return InvalidArgument("train.patience must be >= 0");
  if (!(min_improvement >= 0 && min_improvement < 1))
    return InvalidArgument("train.min_improvement must be in [0, 1)");
  if (threads < 0) return InvalidArgument("train.threads must be >= 0");
  if (checkpoint_every < 1) return InvalidArgument("train.checkpoint_every must be >= 1");
  if (Result<torch::Device> d = ParseDevice(device); !d.ok()) return d.status();
  return Status::Ok();
}

Result<torch::Device> ParseDevice(const std::string& name) {
  try {
    const torch::Device d(name);
    if (d.is_cuda() && !torch::cuda::is_available())
      return InvalidArgument("device '" + name +
                             "': this LibTorch has no CUDA device (Debian's is CPU-only; build "
                             "glass against a CUDA LibTorch to use one)");
    if (!d.is_cpu() && !d.is_cuda())
      return InvalidArgument("device '" + name + "': use cpu or cuda");
    return d;
  } catch (const c10::Error&) {
    return InvalidArgument("device '" + name + "': not a device name (cpu, cuda, cuda:1)");
  }
}

void SetTorchThreads(int threads, int blas_threads) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(threads > 0 ? threads : cores);
  // OpenBLAS single-threaded unless asked: its pool and torch's OpenMP pool would spin against
  // each other between ops, a training step's GEMMs (16-48 rows) are memory-bound and gained at
  // most 4% from a second BLAS thread (bench_vae TrainStepReal), and a threaded GEMM changed the
  // trained weights with the thread count (a killed run resumed on another count diverged).
  ConfigureProcess(blas_threads);
}

namespace {

// Copies of a module's parameters and buffers, to roll back to after a NaN or an interrupt.
struct Snapshot {
  std::vector<torch::Tensor> tensors;
  void Take(torch::nn::Module& m) {
    torch::NoGradGuard g;
    tensors.clear();
    for (const auto& p : m.parameters()) tensors.push_back(p.detach().clone());
    for (const auto& b : m.buffers()) tensors.push_back(b.detach().clone());
  }
  void Restore(torch::nn::Module& m) const {
    torch::NoGradGuard g;
    size_t i = 0;
    for (auto& p : m.parameters()) p.copy_(tensors[i++]);
    for (auto& b : m.buffers()) b.copy_(tensors[i++]);
  }
};

}  // namespace

// Relative damping of ARAPReg's rotation block during training (TorchArapHessian): large enough
// to keep C_i invertible on the noise an untrained decoder emits, far below the weights' effect.
constexpr double kTrainingDamping = 1e-6;

VaeStepper::VaeStepper(Vae vae, const MatrixX3i& F, const TrainOptions& options, WeightType weights)
    : vae_(vae),
      o_(options),
      hessian_(F, static_cast<int>(vae->options().num_vertices), weights, kTrainingDamping),
      adam_(vae->parameters(), AdamOptions{options.learning_rate}) {
  if (!vae->parameters().front().is_cuda())
    gen_ = at::make_generator<at::CPUGeneratorImpl>(static_cast<uint64_t>(options.seed));
}

StepLosses VaeStepper::Step(const torch::Tensor& x, std::mt19937* rng) {
  const int64_t B = x.size(0);
  const VaeEncoding enc = vae_->Encode(x);
  const torch::Tensor z = enc.mean + torch::exp(enc.log_std.clamp(-20.0, 5.0)) *
                                         torch::randn(enc.mean.sizes(), gen_, enc.mean.options());
  torch::Tensor energy = torch::zeros({}, z.options());
  const bool arapreg = o_.sigma > 0 && step_++ % o_.energy_every == 0;
  // The ARAPReg subset: energy_samples random codes of the batch, or all of them.
  torch::Tensor rows;
  int64_t M = B;
  if (arapreg && o_.energy_samples > 0 && o_.energy_samples < B) {
    std::vector<int64_t> pick(B);
    std::iota(pick.begin(), pick.end(), 0);
    std::shuffle(pick.begin(), pick.end(), *rng);
    pick.resize(o_.energy_samples);
    rows = torch::tensor(pick, torch::kInt64).to(x.device());
    M = o_.energy_samples;
  }
  torch::Tensor decoded;
  if (arapreg && o_.energy_penalty == EnergyPenalty::kTrace) {
    // Trace penalty, exact (V = I_K) or by probes: the JVP shares the decode's products.
    const int64_t K = z.size(1);
    const int64_t P = o_.energy_probes > 0 ? std::min<int64_t>(o_.energy_probes, K) : K;
    auto [X, JV] = vae_->DecodeWithJvp(z, OrthonormalProbes(M, K, P, z.options(), gen_), rows);
    decoded = X;
    const torch::Tensor rest = (rows.defined() ? X.index_select(0, rows) : X).detach();
    energy =
        ArapRegProbePenalty(hessian_, rest, JV, static_cast<double>(K) / static_cast<double>(P));
  } else {
    decoded = vae_->Decode(z);
    if (arapreg)
      energy = ArapRegLoss(*vae_, hessian_, rows.defined() ? z.index_select(0, rows) : z,
                           o_.energy_penalty, o_.energy_exponent);
  }
  const torch::Tensor rec = ReconstructionLoss(decoded, x);
  torch::Tensor total = rec;
  torch::Tensor gauss = torch::zeros({}, rec.options());
  if (B >= 2 && o_.gaussian_weight > 0) {
    gauss = GaussianMomentLoss(z);
    total = total + o_.gaussian_weight * gauss;
  }
  if (arapreg) total = total + o_.sigma * energy;
  torch::Tensor limp = torch::zeros({}, rec.options());
  if (o_.limp_weight > 0 && B >= 2) {
    limp = LimpArapLoss(*vae_, hessian_, z, decoded, gen_);
    total = total + o_.limp_weight * limp;
  }
  StepLosses l{rec.item<double>(), gauss.item<double>(), energy.item<double>(), limp.item<double>(),
               total.item<double>()};
  const std::pair<double, const char*> terms[] = {{l.reconstruction, "reconstruction"},
                                                  {l.gaussian, "gaussian"},
                                                  {l.energy, "energy (ARAPReg)"},
                                                  {l.limp, "LIMP-ARAP"},
                                                  {l.total, "total"}};
  for (const auto& [v, name] : terms)
    if (!std::isfinite(v)) {
      l.non_finite = name;
      adam_.ZeroGrad();
      return l;
    }
  total.backward();
  adam_.Step();
  return l;
}

Result<TrainSummary> TrainVae(Vae& vae, const torch::Tensor& shapes_in, const MatrixX3i& F,
                              const TrainOptions& o, const TrainCallbacks& cb) {
  GLASS_RETURN_IF_ERROR(o.Validate());
  const int64_t S = shapes_in.size(0);
  if (S < 1) return InvalidArgument("training needs at least one shape");
  if (shapes_in.size(1) != vae->options().num_vertices)
    return InvalidArgument("training shapes have " + std::to_string(shapes_in.size(1)) +
                           " vertices, the model " + std::to_string(vae->options().num_vertices));
  Result<torch::Device> device = ParseDevice(o.device);
  if (!device.ok()) return device.status();
  const WeightType weights = o.arap_weights;
  const ScopedThreads scoped_threads(o.threads);  // this thread only, restored on return
  const auto dtype = vae->parameters().front().scalar_type();
  vae->to(*device);
  const torch::Tensor shapes = shapes_in.to(*device, dtype);
  if (device->is_cuda()) torch::manual_seed(static_cast<uint64_t>(o.seed));  // CPU: own generator
  std::mt19937 rng(static_cast<uint32_t>(o.seed));
  VaeStepper stepper(vae, F, o, weights);
  vae->train();

  TrainSummary summary;
  Snapshot good;
  good.Take(*vae);
  // Anchored batches: `per` anchors (cycling through `anchor_order`) + the others in order.
  const BatchSplit split = SplitBatches(S, o);
  const int64_t A = split.anchors, per = split.per_batch, others = split.others, take = split.take;
  std::vector<int64_t> order(others), anchor_order(A);
  std::iota(order.begin(), order.end(), A);
  std::iota(anchor_order.begin(), anchor_order.end(), 0);
  size_t next_anchor = 0;
  double best = INFINITY;
  int since_best = 0;
  const auto start = Clock::now();
  auto stop_requested = [&] { return cb.stop && cb.stop->load(); };

  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    const auto epoch_start = Clock::now();
    std::shuffle(order.begin(), order.end(), rng);
    if (A > per) std::shuffle(anchor_order.begin(), anchor_order.end(), rng);
    EpochReport r;
    r.epoch = epoch;
    r.epochs = o.epochs;
    int steps = 0;
    for (int64_t b0 = 0; b0 < others; b0 += take) {
      if (stop_requested()) {
        good.Restore(*vae);
        summary.interrupted = true;
        break;
      }
      const int64_t B = std::min<int64_t>(take, others - b0);
      std::vector<int64_t> batch;
      for (int64_t a = 0; a < per; ++a) {
        batch.push_back(anchor_order[next_anchor]);
        next_anchor = (next_anchor + 1) % anchor_order.size();
      }
      batch.insert(batch.end(), order.begin() + b0, order.begin() + b0 + B);
      const torch::Tensor idx = torch::tensor(batch, torch::kInt64).to(*device);
      const torch::Tensor x = shapes.index_select(0, idx);
      const StepLosses l = stepper.Step(x, &rng);
      if (l.non_finite) {
        good.Restore(*vae);
        if (cb.on_checkpoint && epoch > 1) GLASS_RETURN_IF_ERROR(cb.on_checkpoint(epoch - 1));
        return Status(StatusCode::kNumericalError,
                      std::string("non-finite ") + l.non_finite + " loss at epoch " +
                          std::to_string(epoch) + ", step " + std::to_string(steps + 1) +
                          "; training stopped, the model keeps the weights of epoch " +
                          std::to_string(epoch - 1) + " (try a smaller learning_rate or sigma)");
      }
      r.reconstruction += l.reconstruction;
      r.gaussian += l.gaussian;
      r.energy += l.energy;
      r.limp += l.limp;
      r.total += l.total;
      ++steps;
    }
    if (summary.interrupted) {
      if (cb.on_checkpoint && summary.epochs_run > 0)
        GLASS_RETURN_IF_ERROR(cb.on_checkpoint(summary.epochs_run));
      break;
    }
    r.reconstruction /= steps;
    r.gaussian /= steps;
    r.energy /= steps;
    r.limp /= steps;
    r.total /= steps;
    r.seconds = Since(epoch_start);
    const double elapsed = Since(start);
    r.eta_seconds = elapsed / epoch * (o.epochs - epoch);
    good.Take(*vae);
    summary.epochs_run = epoch;
    summary.last = r;
    if (r.reconstruction < best * (1.0 - o.min_improvement)) {
      best = r.reconstruction;
      since_best = 0;
    } else {
      ++since_best;
    }
    summary.early_stopped =
        o.patience > 0 && since_best >= o.patience && (!cb.may_stop_early || cb.may_stop_early());
    const bool go_on = cb.on_epoch ? cb.on_epoch(r) : true;
    if (!go_on || stop_requested()) summary.interrupted = true;
    const bool last = epoch == o.epochs || summary.early_stopped || summary.interrupted;
    if (cb.on_checkpoint && (epoch % o.checkpoint_every == 0 || last))
      GLASS_RETURN_IF_ERROR(cb.on_checkpoint(epoch));
    if (last) break;
  }
  vae->eval();
  summary.seconds = Since(start);
  return summary;
}

}  // namespace glass
