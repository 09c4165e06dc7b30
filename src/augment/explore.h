// One seed of GLASS exploration (paper Algorithm 1, Sec. 3.3 steps (i)–(iii)): the latent Hessian
// at the seed's code, its low-eigenvalue directions, energy-bounded steps, MMR pruning and ARAP
// projection. Every piece is a function of its inputs and one seeded generator, so a seed's result
// does not depend on which thread runs it or on what other seeds did.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "augment/options.h"
#include "augment/orientation.h"
#include "common/comm.h"
#include "common/mesh.h"
#include "common/status.h"
#include "solvers/projection.h"
#include "vae/shape_vae.h"

namespace glass {

// The k smallest eigenpairs of a symmetric K×K matrix.
struct LatentModes {
  Eigen::VectorXd values;  // k eigenvalues, ascending
  // K×k columns, column i for values(i): orthonormal (SmallestModes) or G-orthonormal,
  // uᵢᵀGuⱼ = δᵢⱼ (SmallestMetricModes).
  Eigen::MatrixXd vectors;
  bool metric = false;  // vectors are G-orthonormal: a combination Σβ̂ᵢuᵢ has unit shape length
};
// H: K×K symmetric (only its lower triangle is read); 1 ≤ k ≤ K. Errors on NaN/Inf or bad sizes.
Result<LatentModes> SmallestModes(const Eigen::MatrixXd& H, int k);
// The k smallest generalised eigenpairs H u = λ G u (H, G K×K symmetric, G the pullback metric of
// ShapeVae::LatentHessian, PSD): λ is energy per squared shape displacement. G is regularised by
// 1e-10·tr(G)/K·I so that latent directions the decoder ignores (Gu ≈ 0) get huge λ instead of
// breaking the solver. Errors as SmallestModes.
Result<LatentModes> SmallestMetricModes(const Eigen::MatrixXd& H, const Eigen::MatrixXd& G, int k);

// A step z = l + α·d along a unit direction d = Σ β̂_i u_i of the modes.
struct LatentStep {
  Eigen::VectorXd direction;  // K, unit length
  Eigen::VectorXd beta;       // k, β̂ = β/‖β‖
  double alpha = 0.0;         // step length
  // ½ α² Σ β̂_i² λ_i: the second-order change of the energy whose Hessian the modes are.
  double predicted_energy = 0.0;
  bool capped = false;  // α was limited to alpha_max
};
// α = sqrt(2δ / Σ β̂_i² λ_i), capped at alpha_max: with the modes of the exact Hessian the
// predicted change ½α²Σβ̂²λ is δ (the authors' Q is half the Hessian, so their steps give 2δ).
// beta: k raw weights (β ~ N(0, I_k)), not all zero; curvatures ≤ 0 (numerical noise) cap α.
// With metric modes the rule holds for the G-unit direction Σβ̂ᵢuᵢ; the step returned is the same
// latent vector with a unit direction and α its latent length (the cap applies to that length).
LatentStep EnergyBoundedStep(const LatentModes& modes, const Eigen::VectorXd& beta, double delta,
                             double alpha_max);

// Flattened shapes (3N coordinates) scaled to unit length, stored as rows for max-cosine
// queries: one matrix product per query batch, so the MMR term stays fast for thousands of shapes.
class CosineSet {
 public:
  explicit CosineSet(int num_vertices);
  void Add(const MatrixX3d& X);  // X #V×3 (a zero shape is an error of the caller: asserted)
  int size() const { return size_; }
  // For each query (#V×3): max over the set of cos(query, r); −1 for an empty set.
  Eigen::VectorXd MaxCosine(const std::vector<MatrixX3d>& queries) const;

 private:
  int dim_, size_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows_;  // capacity×3N
};

// cos(a, b) of the flattened coordinates of a and b (#V×3 each).
double ShapeCosine(const MatrixX3d& a, const MatrixX3d& b);

// Maximal marginal relevance (paper Sec. 3.3 (ii)): the index of the candidate maximising
// γ·cos(w, W) − (1−γ)·max_{r∈R} cos(w, r). candidates: each #V×3; seed W #V×3; set R. scores (if
// given) receives every candidate's score. Ties go to the lower index.
int MmrSelect(const std::vector<MatrixX3d>& candidates, const MatrixX3d& seed, const CosineSet& set,
              double gamma, Eigen::VectorXd* scores = nullptr);

// Seconds spent in each part of one seed's exploration (the benchmark's cost split).
struct SeedTimings {
  double encode = 0, hessian = 0, eigen = 0, decode = 0, mmr = 0, projection = 0;
};

struct SeedResult {
  bool accepted = false;  // projected below the tolerance (or already below it)
  bool projected = true;  // false with options.project off: the candidate was kept as it is
  ProjectionOutcome outcome = ProjectionOutcome::kFailed;
  Status status;                // why a kFailed seed failed
  MatrixX3d shape;              // #V×3 the new shape (data units) when accepted
  Eigen::VectorXd code;         // K, the winning candidate's code l + α d
  Eigen::VectorXd eigenvalues;  // k eigenvalues of the latent Hessian at l, ascending
  double alpha = 0.0;           // the winner's step length (after halvings)
  // Quadratic rule: times the winner's α was halved (max_step_energy); energy rule: decodes of
  // its α search.
  int halvings = 0;
  double predicted_energy = 0;  // its ½α²Σβ̂²λ
  double energy_before = 0.0;   // E_rel(candidate | W)
  double energy_after = 0.0;    // E_rel(shape | W) (accepted only; else = energy_before)
  int winner = 0;               // index among the s candidates
  SeedTimings timings;
  // selection = farthest only: the other accepted candidates, each as its own result (no
  // alternatives of their own), in candidate order; the committer picks among them and this one.
  std::vector<SeedResult> alternatives;
};

// The committer's choice (selection = farthest, CandidateSelection::kFarthest; under mmr r has no
// alternatives and this is OrientFarthest of r alone): of r and its alternatives, the accepted
// candidate whose OrientFarthest pose (turned onto one of `landmarks`, each #V×3, or, with none
// or when farther, as it is) is farthest from `set_normalized` (the set so far, NormalizeEach'd);
// ties keep the lower candidate index. Returns it as explored (shape unturned, alternatives
// dropped) and its pose in `oriented`; r without alternatives when none is accepted.
SeedResult FarthestCandidate(SeedResult r, const std::vector<MatrixX3d>& landmarks,
                             const std::vector<MatrixX3d>& set_normalized, Oriented* oriented);

// A seed's result as bytes and back (every field, the shape's coordinates bit for bit): how the
// ranks of an MPI job hand their seeds to rank 0. Read returns false on a short or bad message.
void WriteSeedResult(const SeedResult& r, ByteWriter* out);
bool ReadSeedResult(ByteReader* in, SeedResult* r);

// `options` with every energy threshold in relative units for seed W (#V×3, faces F): unchanged
// for kRelative; for kPaper each is multiplied by W's uniform-strain ratio 1/PaperEnergyScale.
AugmentOptions InRelativeUnits(const AugmentOptions& options, const MatrixX3d& W,
                               const MatrixX3i& F);

// Explores one seed W (#V×3, data units, the model's topology): candidates from the model `vae`,
// MMR against `set` (shapes in the model's normalised space, see ShapeVae::normalization()), the
// winner projected with respect to W. `rng_seed` drives the β draws. Thresholds are converted
// with InRelativeUnits; every energy reported is relative.
SeedResult ExploreSeed(const ShapeVae& vae, const MatrixX3d& W, const CosineSet& set,
                       const AugmentOptions& options, uint64_t rng_seed);

// ProjectionOptions from the augment options (tolerance, reject, solver); error on a bad solver.
Result<ProjectionOptions> ProjectionOptionsFor(const AugmentOptions& options);

// A 64-bit generator seed from the run seed and up to two indices (SplitMix64 finaliser), so
// neighbouring seeds give unrelated streams.
uint64_t MixSeed(uint64_t seed, uint64_t a, uint64_t b = 0);

}  // namespace glass
