// The GLASS VAE as a torch-free object: create or load a model, train it on poses of one mesh,
// encode, decode, sample and interpolate (paper Sec. 3.2). A model file holds the weights, the
// options, the normalisation and the template faces, so it alone decodes meshes.
//
// Units: Encode takes and Decode returns positions in the training data's units; internally the
// model works on poses normalised by ONE transform for the whole dataset (bounding box of all
// training poses centred, its diagonal scaled to 1), so relative size and placement of poses
// survive — per-pose scaling (the authors' choice) would change ARAP energies between poses.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "common/comm.h"
#include "common/mesh.h"
#include "common/status.h"
#include "io/normalization.h"
#include "solvers/geometry.h"
#include "vae/options.h"

namespace glass {

// For an application's main (process-wide): torch's default intra-op threads (0 = the cores
// available), OpenBLAS single-threaded and the allocator setting of ConfigureProcess.
void SetVaeThreads(int threads);
// For an application's main before inference from several worker threads at once (benchmarks):
// SetVaeThreads(1).
void SetVaeInferenceThreads();

// Runs the calling thread's torch and OpenMP work on `threads` threads (0 = the cores available)
// while it lives and restores the thread's count after: a thread-local setting (the thread's
// OpenMP ICV, set after torch's lazy per-thread initialisation, which would reset it), so library
// code never changes the process's. Exploration workers run on 1 each; a training on its own.
class ScopedThreads {
 public:
  explicit ScopedThreads(int threads);
  ~ScopedThreads();
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;

 private:
  int previous_;
};

class ShapeVae {
 public:
  // A freshly initialised model (weights from `seed`) for poses with faces F (#F×3) of
  // `num_vertices` vertices; `normalization` maps data units to the model's space.
  static Result<ShapeVae> Create(const VaeOptions& options, const MatrixX3i& F, int num_vertices,
                                 const Normalization& normalization, int64_t seed = 0,
                                 const std::string& device = "cpu");
  // Reads a model file written by Save; errors name the file (missing, not a glass model,
  // truncated, wrong format version).
  static Result<ShapeVae> Load(const std::string& path, const std::string& device = "cpu");
  // Writes atomically (temporary + rename): the file is complete or unchanged.
  Status Save(const std::string& path) const;
  // The bytes Save writes, and the model they hold (`name` labels errors): how an MPI job's
  // rank 0 hands its model to the other ranks.
  Result<std::string> ToBytes() const;
  static Result<ShapeVae> FromBytes(const std::string& bytes, const std::string& name,
                                    const std::string& device = "cpu");

  // Trains on `poses` (each #V×3, data units) warm-starting from the current weights.
  // on_epoch gets each epoch's report (return false to stop); if checkpoint_path is not empty the
  // model is saved there every options.checkpoint_every epochs, at the end, and after a NaN with
  // the last good weights. `stop` (optional) is polled every step. may_stop_early (optional):
  // early stopping only fires once it returns true (TrainCallbacks::may_stop_early);
  // anchors_behind (optional): the anchors that held it off (TrainCallbacks::anchors_behind).
  // comm (optional): every rank of it trains this same model data-parallel
  // (TrainCallbacks::comm); only rank 0 should pass callbacks and a checkpoint path.
  Result<TrainSummary> Train(const std::vector<MatrixX3d>& poses, const TrainOptions& options,
                             const std::function<bool(const EpochReport&)>& on_epoch = {},
                             const std::string& checkpoint_path = "",
                             const std::atomic<bool>* stop = nullptr,
                             const std::function<bool()>& may_stop_early = {},
                             const std::function<std::vector<int64_t>()>& anchors_behind = {},
                             const Comm* comm = nullptr);

  // Code means of `poses` (each #V×3, data units): #poses×K. Runs the encoder in eval mode (and
  // restores train mode when called from a training callback), so BatchNorm statistics stay put.
  Result<Eigen::MatrixXd> Encode(const std::vector<MatrixX3d>& poses) const;
  // How well the model reconstructs each pose (#V×3, data units): the mean vertex distance
  // between D(E(P)) (the code mean) and P over P's bounding-box diagonal; one per pose. Errors on
  // a wrong vertex count or a pose of zero size.
  Result<std::vector<double>> ReconstructionErrors(const std::vector<MatrixX3d>& poses) const;
  // Decodes codes Z (#codes×K) to poses in data units.
  std::vector<MatrixX3d> Decode(const Eigen::MatrixXd& Z) const;
  // As Decode, in the model's normalised space.
  std::vector<MatrixX3d> DecodeNormalized(const Eigen::MatrixXd& Z) const;
  // `count` codes z ~ N(0, scale² I) from a generator seeded with `seed`: count×K.
  Eigen::MatrixXd SampleCodes(int count, uint64_t seed, double scale = 1.0) const;
  // `frames` codes on the segment a → b (K each), endpoints included (frames ≥ 2): frames×K.
  static Eigen::MatrixXd InterpolateCodes(const Eigen::VectorXd& a, const Eigen::VectorXd& b,
                                          int frames);
  // The latent Hessian H̄ = Jᵀ H J / Σw‖e‖² of the relative energy z ↦ E(D(z) | D(z0)) / Σw‖e‖² at
  // z0 (K), in double precision with the exact decoder Jacobian: K×K, symmetric PSD. With
  // `metric`, also the pullback of the shape metric G = JᵀJ / #V (K×K, symmetric PSD): dᵀGd is the
  // mean squared vertex displacement (normalised space, unit diagonal) of a latent step d, to
  // first order. With secant_step ε > 0, J is the central secant (D(z0 + εe_k) − D(z0 − εe_k))
  // / 2ε (2K decodes in one batch) instead of the exact derivative: H̄ is then the exact ARAP
  // Hessian at D(z0) seen through the decoder's slope averaged over ±ε (the GLASS authors take a
  // finite difference with ε = 0.1), still symmetric PSD.
  Eigen::MatrixXd LatentHessian(const Eigen::VectorXd& z0,
                                WeightType weights = WeightType::kCotangentClamped,
                                Eigen::MatrixXd* metric = nullptr, double secant_step = 0.0) const;

  // The latent energy field of latent-space MCMC (eval/mcmc.h): for each code z_m (row m of Z,
  // #codes×K) the smallest relative ARAP energy of its decode against the rest poses `rests`
  // (each #V×3, data units, e.g. the landmarks), U_m = min_k E(D(z_m) | R_k) / Σw‖e_k‖² (a
  // vector of #codes), in double precision; with grad, ∂U_m/∂z_m into its row m (#codes×K), the
  // gradient of the minimising k (rotations fitted exactly, by the envelope theorem).
  Result<Eigen::VectorXd> LatentEnergy(const Eigen::MatrixXd& Z,
                                       const std::vector<MatrixX3d>& rests,
                                       Eigen::MatrixXd* grad = nullptr,
                                       WeightType weights = WeightType::kCotangentClamped) const;

  const VaeOptions& options() const;
  const MatrixX3i& faces() const;
  const Normalization& normalization() const;
  int num_vertices() const;
  int latent_dim() const;
  int epochs_trained() const;  // over every Train call, recorded in the model file

 private:
  // Load and FromBytes: the model file's contents from `in`; `path` names it in errors.
  static Result<ShapeVae> LoadStream(std::istream& in, const std::string& path,
                                     const std::string& device);
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace glass
