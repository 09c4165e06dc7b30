#include "vae/trainer.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>
#include <vector>

#include "common/format.h"
#include "common/limits.h"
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
  if (!(plateau_decay > 0 && plateau_decay <= 1))
    return InvalidArgument("train.plateau_decay must be in (0, 1]");
  if (max_rate_decays < 0) return InvalidArgument("train.max_rate_decays must be >= 0");
  if (anchor_boost < 1 || anchor_boost > 16)
    return InvalidArgument("train.anchor_boost must be in [1, 16]");
  if (!(min_improvement >= 0 && min_improvement < 1))
    return InvalidArgument("train.min_improvement must be in [0, 1)");
  GLASS_RETURN_IF_ERROR(CheckThreadCount("train.threads", threads));
  if (micro_batches < 0 || micro_batches > 65536)
    return InvalidArgument("train.micro_batches must be in 0..65536");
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

// The first loss term of l that is NaN/Inf (the step must not be applied), or null.
const char* NonFiniteTerm(const StepLosses& l) {
  const std::pair<double, const char*> terms[] = {{l.reconstruction, "reconstruction"},
                                                  {l.gaussian, "gaussian"},
                                                  {l.energy, "energy (ARAPReg)"},
                                                  {l.limp, "LIMP-ARAP"},
                                                  {l.total, "total"}};
  for (const auto& [v, name] : terms)
    if (!std::isfinite(v)) return name;
  return nullptr;
}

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

StepLosses VaeStepper::Step(const torch::Tensor& x, std::mt19937* rng,
                            const torch::Tensor& row_weights) {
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
  const torch::Tensor rec = row_weights.defined() ? ReconstructionLoss(decoded, x, row_weights)
                                                  : ReconstructionLoss(decoded, x);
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
  if ((l.non_finite = NonFiniteTerm(l))) {
    adam_.ZeroGrad();
    return l;
  }
  total.backward();
  adam_.Step();
  return l;
}

namespace {

// Shard m of a batch of B rows in S shards: rows [m·B/S, (m+1)·B/S).
int64_t ShardBegin(int64_t m, int64_t B, int64_t S) { return m * B / S; }

// Doubles of a tensor (any float dtype, any shape), flattened.
std::vector<double> ToDoubles(const torch::Tensor& t) {
  const torch::Tensor d = t.detach().to(torch::kCPU, torch::kDouble).contiguous();
  return std::vector<double>(d.data_ptr<double>(), d.data_ptr<double>() + d.numel());
}

// Fixed-point exponent for summing up to `terms` values of magnitude ≤ max: values scaled by
// 2^shift fit in 62 − ⌈log₂ terms⌉ bits, so the integer sum of `terms` of them cannot overflow.
int FixedPointShift(double max, int64_t terms) {
  int e = 0;
  std::frexp(max, &e);  // max < 2^e
  int bits = 0;
  while ((int64_t{1} << bits) < terms) ++bits;
  // Capped so that 2^shift stays a finite double (a gradient below 2^-900 is zero to float).
  return std::min(62 - bits - e, 1000);
}

// x rounded to the nearest integer, ties to even (the default rounding mode): one instruction.
inline int64_t RoundToInt64(double x) {
#if defined(__x86_64__)
  return _mm_cvtsd_si64(_mm_set_sd(x));
#else
  return std::llrint(x);
#endif
}

// fixed[k] += round(g[k] · 2^shift): exact scaling (a power of two), one rounding.
template <class T>
void AddFixedPoint(const T* g, int64_t n, int shift, int64_t* fixed) {
  const double scale = std::ldexp(1.0, shift);
  at::parallel_for(0, n, 1 << 15, [&](int64_t b, int64_t e) {
    for (int64_t k = b; k < e; ++k) fixed[k] += RoundToInt64(static_cast<double>(g[k]) * scale);
  });
}

// g[k] = fixed[k] · 2^−shift, rounded once to T.
template <class T>
void FromFixedPoint(const int64_t* fixed, int64_t n, int shift, T* g) {
  const double scale = std::ldexp(1.0, -shift);
  at::parallel_for(0, n, 1 << 15, [&](int64_t b, int64_t e) {
    for (int64_t k = b; k < e; ++k) g[k] = static_cast<T>(static_cast<double>(fixed[k]) * scale);
  });
}

}  // namespace

Result<StepLosses> VaeStepper::StepSharded(const torch::Tensor& x, std::mt19937* rng,
                                           const Comm& comm, int shards_in, bool stop,
                                           const torch::Tensor& row_weights) {
  const int64_t B = x.size(0), N = x.size(1);
  const int64_t S = std::max<int64_t>(1, std::min<int64_t>(shards_in, B));
  const int rank = comm.rank(), ranks = comm.size();
  auto mine = [&](int64_t m) { return m % ranks == rank; };
  const int64_t K = vae_->options().latent_dim;
  const auto opts = x.options();

  // Every random draw is the whole batch's, in Step's order, on every rank.
  const torch::Tensor noise = torch::randn({B, K}, gen_, opts);
  const bool arapreg = o_.sigma > 0 && step_++ % o_.energy_every == 0;
  std::vector<int64_t> pick(B);
  std::iota(pick.begin(), pick.end(), 0);
  if (arapreg && o_.energy_samples > 0 && o_.energy_samples < B) {
    std::shuffle(pick.begin(), pick.end(), *rng);
    pick.resize(o_.energy_samples);
  }
  const int64_t M = static_cast<int64_t>(pick.size());
  const bool trace = arapreg && o_.energy_penalty == EnergyPenalty::kTrace;
  const int64_t P = o_.energy_probes > 0 ? std::min<int64_t>(o_.energy_probes, K) : K;
  const torch::Tensor probes = trace ? OrthonormalProbes(M, K, P, opts, gen_) : torch::Tensor();
  const bool gaussian = B >= 2 && o_.gaussian_weight > 0;

  // Phase 1: encode the own shards; their codes' moment sums Σz (K) and Σzzᵀ (K×K).
  struct Shard {
    int64_t m, b0, b1;
    torch::Tensor z, s1, s2;
  };
  std::vector<Shard> own;
  ByteWriter moments;
  for (int64_t m = 0; m < S; ++m) {
    if (!mine(m)) continue;
    Shard sh{m, ShardBegin(m, B, S), ShardBegin(m + 1, B, S), {}, {}, {}};
    const VaeEncoding enc = vae_->Encode(x.slice(0, sh.b0, sh.b1));
    sh.z = enc.mean + torch::exp(enc.log_std.clamp(-20.0, 5.0)) * noise.slice(0, sh.b0, sh.b1);
    if (gaussian) {
      sh.s1 = sh.z.sum(0);
      sh.s2 = sh.z.t().matmul(sh.z);
      moments.Put(m);
      for (double v : ToDoubles(sh.s1)) moments.Put(v);
      for (double v : ToDoubles(sh.s2)) moments.Put(v);
    }
    own.push_back(std::move(sh));
  }
  // The batch's moment sums, added in shard order on every rank.
  std::vector<double> S1(K, 0.0), S2(K * K, 0.0);
  if (gaussian) {
    std::vector<std::string> all;
    GLASS_RETURN_IF_ERROR(comm.AllGather(moments.bytes(), &all));
    std::vector<std::vector<double>> by_shard(S);
    for (const std::string& bytes : all) {
      ByteReader in(bytes);
      int64_t m = 0;
      while (in.Get(&m)) {
        std::vector<double>& v = by_shard.at(m);
        v.resize(K + K * K);
        for (double& d : v) in.Get(&d);
      }
    }
    for (int64_t m = 0; m < S; ++m)
      for (int64_t i = 0; i < K + K * K; ++i) (i < K ? S1[i] : S2[i - K]) += by_shard[m].at(i);
  }
  const torch::Tensor S1c = torch::tensor(S1, torch::kDouble).to(opts);
  const torch::Tensor S2c = torch::tensor(S2, torch::kDouble).view({K, K}).to(opts);
  const torch::Tensor eye = torch::eye(K, opts);
  // GaussianMomentLoss's terms from the moment sums: μ = S1/B, Σ = (S2 − B μμᵀ)/(B − 1).
  auto moment_loss = [&](const torch::Tensor& s1, const torch::Tensor& s2) {
    const torch::Tensor mu = s1 / static_cast<double>(B);
    const torch::Tensor cov =
        (s2 - static_cast<double>(B) * torch::outer(mu, mu)) / static_cast<double>(B - 1);
    return mu.pow(2).mean() + (cov - eye).pow(2).mean();
  };

  // Phase 2: each own shard's share of every term; the whole batch's value is their sum.
  const std::vector<torch::Tensor> params = vae_->parameters();
  std::vector<std::vector<torch::Tensor>> grads;  // own shard × parameter
  ByteWriter values;
  std::vector<double> local_max(params.size(), 0.0);
  for (Shard& sh : own) {
    std::vector<int64_t> local, in_pick;  // ARAPReg rows of this shard: index in it, in `pick`
    if (arapreg)
      for (int64_t j = 0; j < M; ++j)
        if (pick[j] >= sh.b0 && pick[j] < sh.b1) {
          local.push_back(pick[j] - sh.b0);
          in_pick.push_back(j);
        }
    const double share = M > 0 ? static_cast<double>(local.size()) / static_cast<double>(M) : 0.0;
    torch::Tensor decoded, energy = torch::zeros({}, opts);
    if (trace && !local.empty()) {
      const torch::Tensor rows = torch::tensor(local, torch::kInt64).to(x.device());
      const torch::Tensor V =
          probes.index_select(0, torch::tensor(in_pick, torch::kInt64).to(x.device()));
      auto [X, JV] = vae_->DecodeWithJvp(sh.z, V, rows);
      decoded = X;
      energy = share * ArapRegProbePenalty(hessian_, X.index_select(0, rows).detach(), JV,
                                           static_cast<double>(K) / static_cast<double>(P));
    } else {
      decoded = vae_->Decode(sh.z);
      if (arapreg && !local.empty())
        energy = share * ArapRegLoss(*vae_, hessian_,
                                     sh.z.index_select(
                                         0, torch::tensor(local, torch::kInt64).to(x.device())),
                                     o_.energy_penalty, o_.energy_exponent);
    }
    const torch::Tensor diff2 = (decoded - x.slice(0, sh.b0, sh.b1)).pow(2);
    // Every shard divides by the whole batch's weight, so the shards' terms sum to Step's.
    const torch::Tensor rec = row_weights.defined()
                                  ? (diff2.sum({1, 2}) * row_weights.slice(0, sh.b0, sh.b1)).sum() /
                                        (row_weights.sum() * static_cast<double>(N * 3))
                                  : diff2.sum() / static_cast<double>(B * N * 3);
    torch::Tensor total = rec;
    if (gaussian)  // the batch's moments, differentiable through this shard's codes only
      total = total + o_.gaussian_weight * moment_loss(S1c + (sh.s1 - sh.s1.detach()),
                                                       S2c + (sh.s2 - sh.s2.detach()));
    if (arapreg) total = total + o_.sigma * energy;
    values.Put(sh.m);
    values.Put(rec.item<double>());
    values.Put(energy.item<double>());
    total.backward();
    std::vector<torch::Tensor> g;
    for (size_t i = 0; i < params.size(); ++i) {
      torch::Tensor gi =
          params[i].grad().defined() ? params[i].grad().contiguous() : torch::zeros_like(params[i]);
      params[i].mutable_grad().reset();
      local_max[i] = std::max(local_max[i], gi.abs().max().item<double>());
      g.push_back(gi);
    }
    grads.push_back(std::move(g));
  }

  // Exchange: the shards' loss terms (summed in shard order), the stop flags, the gradients'
  // largest magnitudes (the fixed-point scales).
  values.Put(int64_t{-1});
  values.Put(static_cast<double>(stop));
  for (double v : local_max) values.Put(v);
  std::vector<std::string> all;
  GLASS_RETURN_IF_ERROR(comm.AllGather(values.bytes(), &all));
  std::vector<double> rec_of(S, 0.0), energy_of(S, 0.0), max(params.size(), 0.0);
  StepLosses l;
  for (const std::string& bytes : all) {
    ByteReader in(bytes);
    for (int64_t m; in.Get(&m) && m >= 0;) {
      in.Get(&rec_of.at(m));
      in.Get(&energy_of.at(m));
    }
    double flag = 0;
    in.Get(&flag);
    l.stop = l.stop || flag != 0;
    for (double& mx : max) {
      double v = 0;
      in.Get(&v);
      mx = std::isnan(v) || std::isnan(mx) ? NAN : std::max(mx, v);
    }
  }
  for (int64_t m = 0; m < S; ++m) {
    l.reconstruction += rec_of[m];
    l.energy += energy_of[m];
  }
  if (gaussian) l.gaussian = moment_loss(S1c, S2c).item<double>();
  l.total =
      l.reconstruction + o_.gaussian_weight * l.gaussian + (arapreg ? o_.sigma * l.energy : 0);
  l.non_finite = NonFiniteTerm(l);
  for (double v : max)
    if (!l.non_finite && !std::isfinite(v)) l.non_finite = "gradient";
  if (l.non_finite) {
    adam_.ZeroGrad();
    return l;
  }

  // The gradient: each shard's in fixed point (per parameter tensor, scaled by its largest
  // magnitude over all shards), summed as integers here and over the ranks, so the sum is exact
  // and independent of how the shards are spread; rounded once back to the weights' dtype.
  auto t_fixed = Clock::now();
  int64_t total_size = 0;
  for (const torch::Tensor& p : params) total_size += p.numel();
  std::vector<int64_t> fixed(total_size, 0);
  std::vector<int> shift(params.size(), 0);
  int64_t offset = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    const int64_t n = params[i].numel();
    if (max[i] > 0) {
      shift[i] = FixedPointShift(max[i], S);
      for (const std::vector<torch::Tensor>& g : grads) {
        if (g[i].scalar_type() == torch::kFloat)
          AddFixedPoint(g[i].data_ptr<float>(), n, shift[i], fixed.data() + offset);
        else
          AddFixedPoint(g[i].data_ptr<double>(), n, shift[i], fixed.data() + offset);
      }
    }
    offset += n;
  }
  grads.clear();
  l.seconds_fixed_point = Since(t_fixed);
  const auto t_reduce = Clock::now();
  GLASS_RETURN_IF_ERROR(comm.AllReduceSum(&fixed));
  l.seconds_allreduce = Since(t_reduce);
  t_fixed = Clock::now();
  {
    torch::NoGradGuard no_grad;
    offset = 0;
    for (size_t i = 0; i < params.size(); ++i) {
      const int64_t n = params[i].numel();
      torch::Tensor g = torch::empty_like(params[i]);
      if (g.scalar_type() == torch::kFloat)
        FromFixedPoint(fixed.data() + offset, n, shift[i], g.data_ptr<float>());
      else
        FromFixedPoint(fixed.data() + offset, n, shift[i], g.data_ptr<double>());
      params[i].mutable_grad() = g;
      offset += n;
    }
  }
  l.seconds_fixed_point += Since(t_fixed);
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
  const Comm& comm = cb.comm ? *cb.comm : SelfComm();
  const int shards = o.micro_batches > 0 ? o.micro_batches : comm.size();
  const bool sharded = shards > 1;
  if (sharded && o.limp_weight > 0)
    return InvalidArgument(
        "train.limp_weight pairs codes across the whole batch: train it with "
        "micro_batches 1 (on one rank or replicated on every rank)");
  if (sharded && vae->options().architecture == VaeArchitecture::kPointMlp)
    return InvalidArgument(
        "the point-mlp encoder's batch norm needs the whole batch: use "
        "train.micro_batches 1 (replicated on every rank) or architecture flat");
  VaeStepper stepper(vae, F, o, weights);
  vae->train();
  auto stop_requested = [&] { return cb.stop && cb.stop->load(); };
  // Ranks stop together: a sharded step shares the flags; a replicated one exchanges them.
  bool stop_pending = false;
  auto stop_agreed = [&]() -> Result<bool> {
    if (comm.size() == 1) return stop_requested();
    if (sharded) return stop_pending;
    std::vector<double> flag = {stop_requested() ? 1.0 : 0.0};
    GLASS_RETURN_IF_ERROR(comm.AllReduceMax(&flag));
    return flag[0] != 0;
  };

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
  std::vector<int64_t> anchor_weight(A, 1);  // reconstruction weight of each anchor (anchor_boost)
  double best = INFINITY;
  int since_best = 0;
  bool held_off = false;  // a plateau came and may_stop_early said no
  const auto start = Clock::now();

  for (int epoch = 1; epoch <= o.epochs; ++epoch) {
    const auto epoch_start = Clock::now();
    std::shuffle(order.begin(), order.end(), rng);
    if (A > per) std::shuffle(anchor_order.begin(), anchor_order.end(), rng);
    EpochReport r;
    r.epoch = epoch;
    r.epochs = o.epochs;
    r.learning_rate = stepper.learning_rate();
    int steps = 0;
    for (int64_t b0 = 0; b0 < others; b0 += take) {
      Result<bool> stop_now = stop_agreed();
      if (!stop_now.ok()) return stop_now.status();
      if (*stop_now) {
        good.Restore(*vae);
        summary.interrupted = true;
        break;
      }
      const int64_t B = std::min<int64_t>(take, others - b0);
      std::vector<int64_t> batch;
      std::vector<double> weight;  // each row's reconstruction weight: an anchor's, else 1
      bool boosted = false;
      for (int64_t a = 0; a < per; ++a) {
        const int64_t k = anchor_order[next_anchor];
        batch.push_back(k);
        weight.push_back(static_cast<double>(anchor_weight[k]));
        boosted = boosted || anchor_weight[k] > 1;
        next_anchor = (next_anchor + 1) % anchor_order.size();
      }
      batch.insert(batch.end(), order.begin() + b0, order.begin() + b0 + B);
      weight.resize(batch.size(), 1.0);
      const torch::Tensor idx = torch::tensor(batch, torch::kInt64).to(*device);
      const torch::Tensor x = shapes.index_select(0, idx);
      // Unboosted batches take the unweighted loss, bit for bit the same as before weights.
      const torch::Tensor w =
          boosted ? torch::tensor(weight, torch::kDouble).to(x.options()) : torch::Tensor();
      StepLosses l;
      if (sharded) {
        Result<StepLosses> sl = stepper.StepSharded(x, &rng, comm, shards, stop_requested(), w);
        if (!sl.ok()) return sl.status();
        l = *sl;
        stop_pending = l.stop;
      } else {
        l = stepper.Step(x, &rng, w);
      }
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
    // Once a plateau was held off, may_stop_early is asked every epoch: a lowered rate keeps
    // the loss improving, so the next plateau may come late or never.
    const bool plateau = o.patience > 0 && since_best >= o.patience;
    summary.early_stopped = (plateau || held_off) && (!cb.may_stop_early || cb.may_stop_early());
    if (plateau && !summary.early_stopped) held_off = true;
    // A held-off plateau adapts the training (a lower rate, more weight on the anchors behind)
    // and opens a new patience window, at most max_rate_decays times.
    const bool adapts = o.plateau_decay < 1 || (o.anchor_boost > 1 && A > 0);
    bool decay = plateau && !summary.early_stopped && adapts;
    if (decay && summary.rate_decays >= o.max_rate_decays) {  // converged at the lowest rate
      decay = false;
      summary.early_stopped = true;
    }
    std::vector<int64_t> boost;  // the anchors behind, on a held-off plateau
    if (decay && o.anchor_boost > 1 && cb.anchors_behind)
      for (const int64_t k : cb.anchors_behind())
        if (k >= 0 && k < A) boost.push_back(k);
    const bool go_on = cb.on_epoch ? cb.on_epoch(r) : true;
    if (!go_on || stop_requested()) summary.interrupted = true;
    if (comm.size() > 1) {  // rank 0's callbacks decide for every rank
      std::string decision = {static_cast<char>(summary.early_stopped),
                              static_cast<char>(summary.interrupted), static_cast<char>(decay)};
      for (const int64_t k : boost) decision += std::to_string(k) + ",";
      GLASS_RETURN_IF_ERROR(comm.Broadcast(&decision));
      summary.early_stopped = decision.at(0) != 0;
      summary.interrupted = decision.at(1) != 0;
      decay = decision.at(2) != 0;
      boost.clear();
      for (size_t at = 3, comma; (comma = decision.find(',', at)) != std::string::npos;
           at = comma + 1)
        boost.push_back(std::stoll(decision.substr(at, comma - at)));
    }
    if (decay) {  // the next epoch's rate and batches; a new patience window to use them
      stepper.set_learning_rate(stepper.learning_rate() * o.plateau_decay);
      for (const int64_t k : boost)
        anchor_weight[k] = std::min<int64_t>(anchor_weight[k] * o.anchor_boost, o.batch_size);
      since_best = 0;
      ++summary.rate_decays;
    }
    const bool last = epoch == o.epochs || summary.early_stopped || summary.interrupted;
    if (cb.on_checkpoint && (epoch % o.checkpoint_every == 0 || last))
      GLASS_RETURN_IF_ERROR(cb.on_checkpoint(epoch));
    if (last) break;
  }
  vae->eval();
  summary.anchor_weights = anchor_weight;
  summary.seconds = Since(start);
  return summary;
}

}  // namespace glass
