#include "augment/explore.h"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "common/format.h"
#include "solvers/arap_energy.h"

namespace glass {

namespace {

Eigen::Map<const Eigen::VectorXd> Flat(const MatrixX3d& X) {
  return {X.data(), X.size()};  // row-major: x0 y0 z0 x1 …
}

}  // namespace

Result<LatentModes> SmallestModes(const Eigen::MatrixXd& H, int k) {
  if (H.rows() != H.cols() || H.rows() == 0)
    return InvalidArgument("latent Hessian is " + std::to_string(H.rows()) + "×" +
                           std::to_string(H.cols()) + ", not square");
  if (k < 1 || k > H.rows())
    return InvalidArgument("eigen_directions = " + std::to_string(k) + " is not in 1.." +
                           std::to_string(H.rows()));
  if (!H.allFinite()) return Status(StatusCode::kNumericalError, "latent Hessian has NaN/Inf");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(H);  // ascending eigenvalues
  if (solver.info() != Eigen::Success)
    return Status(StatusCode::kNoConvergence, "latent Hessian eigendecomposition did not converge");
  return LatentModes{solver.eigenvalues().head(k), solver.eigenvectors().leftCols(k)};
}

LatentStep EnergyBoundedStep(const LatentModes& modes, const Eigen::VectorXd& beta, double delta,
                             double alpha_max) {
  assert(beta.size() == modes.values.size() && beta.norm() > 0);
  LatentStep s;
  s.beta = beta / beta.norm();
  // U β̂ is unit because U's columns are orthonormal; normalising again removes rounding.
  s.direction = modes.vectors * s.beta;
  s.direction.normalize();
  const double curvature = s.beta.cwiseAbs2().dot(modes.values);  // Σ β̂_i² λ_i = dᵀH̄d
  if (curvature <= 0.0 || 2.0 * delta / curvature >= alpha_max * alpha_max) {
    s.alpha = alpha_max;
    s.capped = true;
  } else {
    s.alpha = std::sqrt(2.0 * delta / curvature);
  }
  s.predicted_energy = 0.5 * s.alpha * s.alpha * std::max(curvature, 0.0);
  return s;
}

CosineSet::CosineSet(int num_vertices) : dim_(3 * num_vertices) {}

void CosineSet::Add(const MatrixX3d& X) {
  assert(X.size() == dim_);
  const double norm = Flat(X).norm();
  assert(norm > 0);
  if (size_ == rows_.rows()) rows_.conservativeResize(std::max<Eigen::Index>(16, 2 * size_), dim_);
  rows_.row(size_++) = Flat(X).transpose() / norm;
}

Eigen::VectorXd CosineSet::MaxCosine(const std::vector<MatrixX3d>& queries) const {
  const int q = static_cast<int>(queries.size());
  Eigen::VectorXd best = Eigen::VectorXd::Constant(q, -1.0);
  if (size_ == 0 || q == 0) return best;
  Eigen::MatrixXd Q(dim_, q);
  for (int j = 0; j < q; ++j) Q.col(j) = Flat(queries[j]) / Flat(queries[j]).norm();
  const Eigen::MatrixXd C = rows_.topRows(size_) * Q;  // size×q cosines
  return C.colwise().maxCoeff().transpose();
}

double ShapeCosine(const MatrixX3d& a, const MatrixX3d& b) {
  return Flat(a).dot(Flat(b)) / (Flat(a).norm() * Flat(b).norm());
}

int MmrSelect(const std::vector<MatrixX3d>& candidates, const MatrixX3d& seed, const CosineSet& set,
              double gamma, Eigen::VectorXd* scores) {
  assert(!candidates.empty());
  const Eigen::VectorXd redundancy = set.MaxCosine(candidates);
  Eigen::VectorXd s(candidates.size());
  int best = 0;
  for (int j = 0; j < s.size(); ++j) {
    s(j) = gamma * ShapeCosine(candidates[j], seed) - (1.0 - gamma) * redundancy(j);
    if (s(j) > s(best)) best = j;
  }
  if (scores) *scores = s;
  return best;
}

Result<ProjectionOptions> ProjectionOptionsFor(const AugmentOptions& options) {
  Result<ProjectionSolver> solver = ProjectionSolverFromName(options.projection_solver);
  if (!solver.ok()) return solver.status();
  ProjectionOptions p;
  p.tolerance = options.tolerance;
  p.reject_threshold = options.reject;
  p.solver = *solver;
  return p;
}

uint64_t MixSeed(uint64_t seed, uint64_t a, uint64_t b) {
  auto mix = [](uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  return mix(mix(mix(seed) ^ a) ^ b);
}

SeedResult ExploreSeed(const ShapeVae& vae, const MatrixX3d& W, const CosineSet& set,
                       const AugmentOptions& options, uint64_t rng_seed) {
  SeedResult r;
  auto fail = [&](Status s) {
    r.outcome = ProjectionOutcome::kFailed;
    r.status = std::move(s);
    return r;
  };
  auto t = Clock::now();
  Result<Eigen::MatrixXd> l = vae.Encode({W});
  if (!l.ok()) return fail(l.status());
  const Eigen::VectorXd code = l->row(0).transpose();
  r.timings.encode = Since(t);

  // (i) H̄ at l of z ↦ E_rel(D(z) | D(l)), and its k flattest directions.
  t = Clock::now();
  const Eigen::MatrixXd H = vae.LatentHessian(code);
  r.timings.hessian = Since(t);
  t = Clock::now();
  Result<LatentModes> modes = SmallestModes(H, options.eigen_directions);
  if (!modes.ok()) return fail(modes.status());
  r.eigenvalues = modes->values;
  r.timings.eigen = Since(t);

  // s energy-bounded steps, decoded in one batch.
  t = Clock::now();
  std::mt19937_64 rng(rng_seed);
  std::normal_distribution<double> normal;
  const int k = options.eigen_directions, s = options.samples;
  std::vector<LatentStep> steps;
  Eigen::MatrixXd Z(s + 1, code.size());  // row s: l itself, for residual candidates
  for (int j = 0; j < s; ++j) {
    Eigen::VectorXd beta(k);
    do {
      for (int i = 0; i < k; ++i) beta(i) = normal(rng);
    } while (beta.norm() == 0.0);
    steps.push_back(EnergyBoundedStep(*modes, beta, options.delta, options.alpha_max));
    Z.row(j) = (code + steps.back().alpha * steps.back().direction).transpose();
  }
  Z.row(s) = code.transpose();
  std::vector<MatrixX3d> decoded = vae.DecodeNormalized(Z);
  for (const MatrixX3d& c : decoded)
    if (!c.allFinite()) return fail(Status(StatusCode::kNumericalError, "decoded NaN/Inf"));
  const Normalization& norm = vae.normalization();
  const MatrixX3d seed = norm.Apply(W);
  const MatrixX3d recon = std::move(decoded.back());
  decoded.pop_back();
  auto make_candidate = [&](const MatrixX3d& d) {
    return options.candidates == CandidateMode::kResidual ? MatrixX3d(seed + (d - recon)) : d;
  };
  std::vector<MatrixX3d> candidates;
  for (const MatrixX3d& d : decoded) candidates.push_back(make_candidate(d));
  // Shorten steps whose realised energy is above max_step_energy (relative energy is
  // scale-invariant: measured in the model's space against the normalised seed).
  std::vector<int> halvings(s, 0);
  if (options.max_step_energy > 0) {
    const ArapEnergy energy(seed, vae.faces());
    for (int round = 0; round < options.max_halvings; ++round) {
      std::vector<int> high;
      for (int j = 0; j < s; ++j)
        if (energy.RelativeValue(candidates[j]) > options.max_step_energy) high.push_back(j);
      if (high.empty()) break;
      Eigen::MatrixXd Zh(high.size(), code.size());
      for (size_t h = 0; h < high.size(); ++h) {
        LatentStep& st = steps[high[h]];
        st.alpha *= 0.5;
        st.predicted_energy *= 0.25;
        st.capped = false;
        ++halvings[high[h]];
        Zh.row(h) = (code + st.alpha * st.direction).transpose();
      }
      const std::vector<MatrixX3d> again = vae.DecodeNormalized(Zh);
      for (size_t h = 0; h < high.size(); ++h) {
        if (!again[h].allFinite())
          return fail(Status(StatusCode::kNumericalError, "decoded NaN/Inf"));
        candidates[high[h]] = make_candidate(again[h]);
        Z.row(high[h]) = Zh.row(h);
      }
    }
  }
  r.timings.decode = Since(t);

  // (ii) MMR against the current set, in the model's space.
  t = Clock::now();
  r.winner = MmrSelect(candidates, seed, set, options.mmr_gamma);
  r.code = Z.row(r.winner).transpose();
  r.alpha = steps[r.winner].alpha;
  r.halvings = halvings[r.winner];
  r.predicted_energy = steps[r.winner].predicted_energy;
  r.timings.mmr = Since(t);

  // (iii) projection onto E_rel(· | W) ≤ τ.
  t = Clock::now();
  Result<ProjectionOptions> popts = ProjectionOptionsFor(options);
  if (!popts.ok()) return fail(popts.status());
  const MatrixX3d candidate = norm.Inverse(candidates[r.winner]);
  if (!options.project) {  // the paper's "+perturb" ablations: the candidate as it is
    r.projected = false;
    r.shape = candidate;
    r.energy_before = r.energy_after = ArapEnergy(W, vae.faces()).RelativeValue(candidate);
    r.accepted = std::isfinite(r.energy_before);
    r.outcome = r.accepted ? ProjectionOutcome::kAlreadyFeasible : ProjectionOutcome::kFailed;
    r.timings.projection = Since(t);
    return r;
  }
  ProjectionReport p = ProjectShape(W, vae.faces(), candidate, &r.shape, *popts);
  r.timings.projection = Since(t);
  r.outcome = p.outcome;
  r.status = p.status;
  r.energy_before = p.energy_before;
  r.energy_after = p.energy_after;
  r.accepted = p.outcome == ProjectionOutcome::kProjected ||
               p.outcome == ProjectionOutcome::kAlreadyFeasible;
  if (!r.accepted) r.shape.resize(0, 3);
  return r;
}

}  // namespace glass
