#include "vae/shape_vae.h"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <omp.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <random>
#include <sstream>
#include <thread>

#include "io/atomic_file.h"
#include "io/config.h"
#include "solvers/arap_energy.h"
#include "vae/arap_hessian_torch.h"
#include "vae/model.h"
#include "vae/trainer.h"

namespace glass {

namespace {

constexpr const char* kFormat = "glass-vae-1";

// Poses (each #V×3, double) → (S, N, 3) tensor of `dtype`.
torch::Tensor Stack(const std::vector<MatrixX3d>& poses, torch::Dtype dtype) {
  const int64_t S = static_cast<int64_t>(poses.size()), n = S ? poses[0].rows() : 0;
  torch::Tensor t = torch::empty({S, n, 3}, torch::kDouble);
  for (int64_t s = 0; s < S; ++s)
    std::memcpy(t[s].data_ptr<double>(), poses[s].data(), sizeof(double) * n * 3);
  return t.to(dtype);
}

MatrixX3d ToPose(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU, torch::kDouble).contiguous();
  MatrixX3d X(c.size(0), 3);
  std::memcpy(X.data(), c.data_ptr<double>(), sizeof(double) * X.size());
  return X;
}

torch::Tensor ToTensor(const Eigen::MatrixXd& Z) {
  // Eigen's default is column-major: copy row by row into a row-major tensor.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> R = Z;
  torch::Tensor t = torch::empty({R.rows(), R.cols()}, torch::kDouble);
  std::memcpy(t.data_ptr<double>(), R.data(), sizeof(double) * R.size());
  return t;
}

Eigen::MatrixXd ToMatrix(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kCPU, torch::kDouble).contiguous();
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> R(c.size(0), c.size(1));
  std::memcpy(R.data(), c.data_ptr<double>(), sizeof(double) * R.size());
  return R;
}

}  // namespace

void SetVaeThreads(int threads) { SetTorchThreads(threads); }

ScopedThreads::ScopedThreads(int threads) {
  (void)at::get_num_threads();  // torch's lazy per-thread initialisation, which sets the ICV
  previous_ = omp_get_max_threads();
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  omp_set_num_threads(threads > 0 ? threads : cores);
}

ScopedThreads::~ScopedThreads() { omp_set_num_threads(previous_); }
void SetVaeInferenceThreads() { SetTorchThreads(1); }

struct ShapeVae::Impl {
  VaeOptions options;
  MatrixX3i F;
  Normalization normalization;
  torch::Device device = torch::kCPU;
  Vae vae{nullptr};
  int epochs_trained = 0;
};

Result<ShapeVae> ShapeVae::Create(const VaeOptions& options_in, const MatrixX3i& F,
                                  int num_vertices, const Normalization& normalization,
                                  int64_t seed, const std::string& device) {
  VaeOptions options = options_in;
  options.num_vertices = num_vertices;
  GLASS_RETURN_IF_ERROR(options.Validate());
  if (F.rows() == 0) return InvalidArgument("VAE template has no faces");
  if (F.minCoeff() < 0 || F.maxCoeff() >= num_vertices)
    return InvalidArgument("VAE template faces index outside the " + std::to_string(num_vertices) +
                           " vertices");
  Result<torch::Device> d = ParseDevice(device);
  if (!d.ok()) return d.status();
  ShapeVae m;
  m.impl_ = std::make_shared<Impl>();
  m.impl_->options = options;
  m.impl_->F = F;
  m.impl_->normalization = normalization;
  m.impl_->device = *d;
  {
    // torch::nn layers draw their initial weights from torch's global generator: seed it for
    // the construction only and put its state back, so that creating a model leaves the
    // process's generator as it was (and the weights are those of manual_seed(seed)).
    at::Generator global = at::detail::getDefaultCPUGenerator();
    const at::Tensor state = global.get_state();
    global.set_current_seed(static_cast<uint64_t>(seed));
    m.impl_->vae = Vae(options);
    global.set_state(state);
  }
  m.impl_->vae->to(*d);
  m.impl_->vae->eval();
  return m;
}

Result<std::string> ShapeVae::ToBytes() const {
  Impl& m = *impl_;  // torch modules have no const forward
  ConfigNode config, vae_section;
  WriteConfig(m.options, &vae_section);
  config.SetSection("vae", vae_section);
  config.Write("num_vertices", m.options.num_vertices);
  config.Write("epochs_trained", m.epochs_trained);
  torch::Tensor faces = torch::empty({m.F.rows(), 3}, torch::kInt32);
  std::memcpy(faces.data_ptr<int>(), m.F.data(), sizeof(int) * m.F.size());
  // Serialised to memory: torch's file writer finishes the zip in its destructor and throws
  // there on a full disk (terminate, not an error); Save's bytes reach the disk through
  // WriteFileAtomic, which reports a failed write and removes its temporary.
  std::ostringstream bytes;
  try {
    torch::serialize::OutputArchive archive, weights;
    archive.write("format", c10::IValue(std::string(kFormat)));
    archive.write("config", c10::IValue(config.Dump()));
    archive.write("normalization", c10::IValue(m.normalization.ToJson()));
    archive.write("faces", faces);
    m.vae->save(weights);
    archive.write("model", weights);
    archive.save_to(bytes);
  } catch (const c10::Error& e) {
    return IoError(std::string("cannot serialise the model: ") + e.what_without_backtrace());
  } catch (const std::exception& e) {
    return IoError(std::string("cannot serialise the model: ") + e.what());
  }
  return bytes.str();
}

Status ShapeVae::Save(const std::string& path) const {
  Result<std::string> bytes = ToBytes();
  if (!bytes.ok()) return IoError(path + ": " + bytes.status().message());
  const Status written = WriteFileAtomic(path, *bytes);
  if (!written.ok()) return IoError(path + ": cannot write model: " + written.message());
  return Status::Ok();
}

Result<ShapeVae> ShapeVae::Load(const std::string& path, const std::string& device) {
  // ReadFileToString names a missing path, a directory and a FIFO or device apart.
  Result<std::string> bytes = ReadFileToString(path);
  if (!bytes.ok()) return bytes.status();
  return FromBytes(*bytes, path, device);
}

Result<ShapeVae> ShapeVae::FromBytes(const std::string& bytes, const std::string& name,
                                     const std::string& device) {
  std::istringstream in(bytes);
  return LoadStream(in, name, device);
}

Result<ShapeVae> ShapeVae::LoadStream(std::istream& in, const std::string& path,
                                      const std::string& device) {
  Result<torch::Device> d = ParseDevice(device);
  if (!d.ok()) return d.status();
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(in, *d);
    c10::IValue format, config_text, norm_text;
    if (!archive.try_read("format", format) || !format.isString() ||
        format.toStringRef() != kFormat)
      return ParseError(path + ": not a glass model file (format " + kFormat + ")");
    archive.read("config", config_text);
    archive.read("normalization", norm_text);
    Result<ConfigNode> config = ConfigNode::Parse(config_text.toStringRef(), path + " [config]");
    if (!config.ok()) return config.status();
    VaeOptions options;
    Result<ConfigNode> vae_section = config->Section("vae");
    if (!vae_section.ok()) return vae_section.status();
    GLASS_RETURN_IF_ERROR(ReadConfig(*vae_section, &options));
    int64_t n = 0, epochs = 0;
    GLASS_RETURN_IF_ERROR(config->Read("num_vertices", &n));
    GLASS_RETURN_IF_ERROR(config->Read("epochs_trained", &epochs));
    GLASS_RETURN_IF_ERROR(config->CheckAllRead());
    Result<Normalization> norm =
        Normalization::FromJson(norm_text.toStringRef(), path + " [normalization]");
    if (!norm.ok()) return norm.status();
    torch::Tensor faces;
    archive.read("faces", faces);
    faces = faces.to(torch::kCPU, torch::kInt32).contiguous();
    if (faces.dim() != 2 || faces.size(1) != 3) return ParseError(path + ": bad face table");
    MatrixX3i F(faces.size(0), 3);
    std::memcpy(F.data(), faces.data_ptr<int>(), sizeof(int) * F.size());
    Result<ShapeVae> m = Create(options, F, static_cast<int>(n), *norm, 0, device);
    if (!m.ok()) return Status(m.status().code(), path + ": " + m.status().message());
    torch::serialize::InputArchive weights;
    archive.read("model", weights);
    m->impl_->vae->load(weights);
    m->impl_->vae->to(*d);
    m->impl_->vae->eval();
    m->impl_->epochs_trained = static_cast<int>(epochs);
    return m;
  } catch (const c10::Error& e) {
    return ParseError(path + ": unreadable or truncated model file: " + e.what_without_backtrace());
  }
}

Result<TrainSummary> ShapeVae::Train(
    const std::vector<MatrixX3d>& poses, const TrainOptions& options,
    const std::function<bool(const EpochReport&)>& on_epoch, const std::string& checkpoint_path,
    const std::atomic<bool>* stop, const std::function<bool()>& may_stop_early,
    const std::function<std::vector<int64_t>()>& anchors_behind, const Comm* comm) {
  Impl& m = *impl_;
  for (size_t s = 0; s < poses.size(); ++s)
    if (poses[s].rows() != m.options.num_vertices)
      return InvalidArgument("training pose " + std::to_string(s) + " has " +
                             std::to_string(poses[s].rows()) + " vertices, the model " +
                             std::to_string(m.options.num_vertices));
  std::vector<MatrixX3d> normalized;
  normalized.reserve(poses.size());
  for (const MatrixX3d& P : poses) normalized.push_back(m.normalization.Apply(P));
  const int start_epochs = m.epochs_trained;
  TrainCallbacks cb;
  cb.on_epoch = on_epoch;
  cb.stop = stop;
  cb.may_stop_early = may_stop_early;
  cb.anchors_behind = anchors_behind;
  cb.comm = comm;
  if (!checkpoint_path.empty())
    cb.on_checkpoint = [&](int epoch) {
      m.epochs_trained = start_epochs + epoch;
      return Save(checkpoint_path);
    };
  const auto dtype = m.vae->parameters().front().scalar_type();
  Result<TrainSummary> r = TrainVae(m.vae, Stack(normalized, dtype), m.F, options, cb);
  if (r.ok()) m.epochs_trained = start_epochs + r->epochs_run;
  m.device = m.vae->parameters().front().device();  // TrainVae moved the weights to its device
  m.vae->eval();
  return r;
}

Result<Eigen::MatrixXd> ShapeVae::Encode(const std::vector<MatrixX3d>& poses) const {
  Impl& m = *impl_;  // torch modules have no const forward
  std::vector<MatrixX3d> normalized;
  for (size_t s = 0; s < poses.size(); ++s) {
    if (poses[s].rows() != m.options.num_vertices)
      return InvalidArgument("pose " + std::to_string(s) + " has " +
                             std::to_string(poses[s].rows()) + " vertices, the model " +
                             std::to_string(m.options.num_vertices));
    normalized.push_back(m.normalization.Apply(poses[s]));
  }
  if (poses.empty()) return Eigen::MatrixXd(0, m.options.latent_dim);
  torch::NoGradGuard g;
  const bool training = m.vae->is_training();
  if (training) m.vae->eval();
  const auto dtype = m.vae->parameters().front().scalar_type();
  Eigen::MatrixXd Z = ToMatrix(m.vae->Encode(Stack(normalized, dtype).to(m.device)).mean);
  if (training) m.vae->train();
  return Z;
}

Result<std::vector<double>> ShapeVae::ReconstructionErrors(
    const std::vector<MatrixX3d>& poses) const {
  Result<Eigen::MatrixXd> codes = Encode(poses);
  if (!codes.ok()) return codes.status();
  const std::vector<MatrixX3d> decoded = Decode(*codes);
  std::vector<double> out;
  for (size_t k = 0; k < poses.size(); ++k) {
    const MatrixX3d& P = poses[k];
    const double diagonal = BoundingBoxDiagonal(P);
    if (!(diagonal > 0)) return InvalidArgument("pose " + std::to_string(k) + " has zero size");
    out.push_back((decoded[k] - P).rowwise().norm().mean() / diagonal);
  }
  return out;
}

std::vector<MatrixX3d> ShapeVae::DecodeNormalized(const Eigen::MatrixXd& Z) const {
  Impl& m = *impl_;  // torch modules have no const forward
  assert(Z.cols() == m.options.latent_dim);
  std::vector<MatrixX3d> out;
  if (Z.rows() == 0) return out;
  torch::NoGradGuard g;
  const auto dtype = m.vae->parameters().front().scalar_type();
  const torch::Tensor X = m.vae->Decode(ToTensor(Z).to(m.device, dtype));
  for (int64_t s = 0; s < X.size(0); ++s) out.push_back(ToPose(X[s]));
  return out;
}

std::vector<MatrixX3d> ShapeVae::Decode(const Eigen::MatrixXd& Z) const {
  std::vector<MatrixX3d> out = DecodeNormalized(Z);
  for (MatrixX3d& X : out) X = impl_->normalization.Inverse(X);
  return out;
}

Eigen::MatrixXd ShapeVae::SampleCodes(int count, uint64_t seed, double scale) const {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::MatrixXd Z(count, impl_->options.latent_dim);
  for (int i = 0; i < count; ++i)
    for (int k = 0; k < Z.cols(); ++k) Z(i, k) = normal(rng);
  return Z;
}

Eigen::MatrixXd ShapeVae::InterpolateCodes(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                           int frames) {
  assert(frames >= 2 && a.size() == b.size());
  Eigen::MatrixXd Z(frames, a.size());
  for (int f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f) / (frames - 1);
    Z.row(f) = ((1.0 - t) * a + t * b).transpose();
  }
  return Z;
}

Eigen::MatrixXd ShapeVae::LatentHessian(const Eigen::VectorXd& z0, WeightType weights,
                                        Eigen::MatrixXd* metric, double secant_step) const {
  Impl& m = *impl_;  // torch modules have no const forward
  torch::NoGradGuard g;
  const auto dtype = m.vae->parameters().front().scalar_type();
  const torch::Tensor z = ToTensor(z0.transpose()).to(m.device, dtype);
  const torch::Tensor X = m.vae->Decode(z)[0].to(torch::kDouble);
  torch::Tensor J;
  if (secant_step > 0) {
    // Rows k and K + k: z0 ± εe_k. Divided by the codes' own difference, as rounded in the
    // model's precision, not by 2ε.
    const int64_t K = z.size(1);
    const torch::Tensor E = torch::eye(K, z.options()) * secant_step;
    const torch::Tensor plus = z + E, minus = z - E;
    const torch::Tensor D = m.vae->Decode(torch::cat({plus, minus})).to(torch::kDouble);
    const torch::Tensor dz = (plus - minus).diagonal().to(torch::kDouble);  // (K)
    J = ((D.slice(0, 0, K) - D.slice(0, K, 2 * K)) / dz.view({K, 1, 1}))
            .permute({1, 2, 0})
            .contiguous();
  } else {
    J = m.vae->DecoderJacobian(z)[0].to(torch::kDouble);
  }
  const TorchArapHessian h(m.F, static_cast<int>(m.options.num_vertices), weights);
  if (metric) {
    const torch::Tensor Jf = J.reshape({-1, J.size(-1)});  // (N, 3, K) → (3N, K)
    *metric = ToMatrix(torch::mm(Jf.t(), Jf) / static_cast<double>(m.options.num_vertices));
  }
  return ToMatrix(h.LatentHessian(X, J) / h.RestNorm(X));
}

Result<Eigen::VectorXd> ShapeVae::LatentEnergy(const Eigen::MatrixXd& Z,
                                               const std::vector<MatrixX3d>& rests,
                                               Eigen::MatrixXd* grad, WeightType weights) const {
  Impl& m = *impl_;
  const int64_t n = m.options.num_vertices;
  if (Z.cols() != m.options.latent_dim)
    return InvalidArgument("latent energy: codes have " + std::to_string(Z.cols()) +
                           " entries, the model's latent size is " +
                           std::to_string(m.options.latent_dim));
  if (rests.empty()) return InvalidArgument("latent energy: no rest poses");
  std::vector<MatrixX3d> normalized;
  for (const MatrixX3d& R : rests) {
    if (R.rows() != n)
      return InvalidArgument("latent energy: a rest pose has " + std::to_string(R.rows()) +
                             " vertices, the model " + std::to_string(n));
    normalized.push_back(m.normalization.Apply(R));
  }
  // Each rest pose's exact ARAP energy (solvers/arap_energy.h), built once per call; the energy
  // and its gradient (rotations fitted exactly, envelope theorem) in double, per code, then one
  // backward through the decoder. A torch graph of the energy cost ~10x more (README).
  std::vector<ArapEnergy> energies;
  for (const MatrixX3d& R : normalized) energies.emplace_back(R, m.F, weights);
  const auto dtype = m.vae->parameters().front().scalar_type();
  const int64_t M = Z.rows();
  torch::Tensor z = ToTensor(Z).to(m.device, dtype).requires_grad_(grad != nullptr);
  // Only z's gradient is wanted; the weights' would be accumulated by backward.
  std::vector<bool> had;
  for (torch::Tensor& p : m.vae->parameters()) {
    had.push_back(p.requires_grad());
    p.requires_grad_(false);
  }
  torch::Tensor X;
  {
    std::unique_ptr<torch::NoGradGuard> no_grad;
    if (!grad) no_grad = std::make_unique<torch::NoGradGuard>();
    X = m.vae->Decode(z);  // (M, N, 3)
  }
  const torch::Tensor Xd = X.detach().to(torch::kCPU, torch::kDouble).contiguous();
  torch::Tensor dX = torch::zeros({M, n, 3}, torch::kDouble);
  Eigen::VectorXd out(M);
  at::parallel_for(0, M, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      // Positions of code i as #V×3 (the tensor is row-major (N, 3)).
      const MatrixX3d Xi =
          Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
              Xd[i].data_ptr<double>(), n, 3);
      double best = INFINITY;
      size_t arg = 0;
      ArapEnergy::Rotations R, best_R;
      for (size_t r = 0; r < energies.size(); ++r) {
        const double e = energies[r].Value(Xi, &R) / energies[r].rest_norm();
        if (e < best || r == 0) {
          best = e;
          arg = r;
          std::swap(R, best_R);
        }
      }
      out(i) = best;
      if (grad) {
        MatrixX3d G;
        energies[arg].Gradient(Xi, &G, &best_R);
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
            dX[i].data_ptr<double>(), n, 3) = G / energies[arg].rest_norm();
      }
    }
  });
  if (grad) X.backward(dX.to(X.device(), X.scalar_type()));
  size_t k = 0;
  for (torch::Tensor& p : m.vae->parameters()) p.requires_grad_(had[k++]);
  if (grad) *grad = ToMatrix(z.grad());
  for (Eigen::Index i = 0; i < M; ++i)
    if (!std::isfinite(out(i)))
      return Status(StatusCode::kNumericalError,
                    "latent energy: non-finite energy at code " + std::to_string(i));
  return out;
}

const VaeOptions& ShapeVae::options() const { return impl_->options; }
const MatrixX3i& ShapeVae::faces() const { return impl_->F; }
const Normalization& ShapeVae::normalization() const { return impl_->normalization; }
int ShapeVae::num_vertices() const { return static_cast<int>(impl_->options.num_vertices); }
int ShapeVae::latent_dim() const { return static_cast<int>(impl_->options.latent_dim); }
int ShapeVae::epochs_trained() const { return impl_->epochs_trained; }

}  // namespace glass
