#include "augment/explore.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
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

Result<LatentModes> SmallestMetricModes(const Eigen::MatrixXd& H, const Eigen::MatrixXd& G, int k) {
  if (H.rows() != H.cols() || H.rows() == 0 || G.rows() != H.rows() || G.cols() != H.cols())
    return InvalidArgument("latent Hessian " + std::to_string(H.rows()) + "×" +
                           std::to_string(H.cols()) + " and metric " + std::to_string(G.rows()) +
                           "×" + std::to_string(G.cols()) + " are not square of one size");
  if (k < 1 || k > H.rows())
    return InvalidArgument("eigen_directions = " + std::to_string(k) + " is not in 1.." +
                           std::to_string(H.rows()));
  if (!H.allFinite() || !G.allFinite())
    return Status(StatusCode::kNumericalError, "latent Hessian or metric has NaN/Inf");
  const double ridge = 1e-10 * std::max(G.trace(), std::numeric_limits<double>::min()) /
                       static_cast<double>(G.rows());
  const Eigen::MatrixXd Gr =
      G + ridge * Eigen::MatrixXd::Identity(G.rows(), G.cols());  // PD for the Cholesky inside
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> solver(H, Gr);  // ascending, G-normal
  if (solver.info() != Eigen::Success)
    return Status(StatusCode::kNoConvergence,
                  "generalised latent eigenproblem did not converge (metric not positive?)");
  return LatentModes{solver.eigenvalues().head(k), solver.eigenvectors().leftCols(k), true};
}

LatentStep EnergyBoundedStep(const LatentModes& modes, const Eigen::VectorXd& beta, double delta,
                             double alpha_max) {
  assert(beta.size() == modes.values.size() && beta.norm() > 0);
  LatentStep s;
  s.beta = beta / beta.norm();
  // U β̂ is unit (in latent space, or in G's metric) because U's columns are orthonormal in it.
  s.direction = modes.vectors * s.beta;
  const double length = s.direction.norm();  // latent length of the (G-)unit direction
  s.direction /= length;
  // Σ β̂_i² λ_i = dᵀH̄d for the (G-)unit d; per unit latent length it is that over length².
  const double curvature = s.beta.cwiseAbs2().dot(modes.values) / (length * length);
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
  ProjectionOptions p;
  p.tolerance = options.tolerance;
  p.reject_threshold = options.reject;
  p.solver = options.projection_solver;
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

SeedResult FarthestCandidate(SeedResult r, const std::vector<MatrixX3d>& landmarks,
                             const std::vector<MatrixX3d>& set_normalized, Oriented* oriented) {
  const SeedTimings timings = r.timings;  // the seed's: they cover every candidate's projection
  std::vector<SeedResult> pool;
  for (SeedResult& a : r.alternatives)
    if (a.accepted) pool.push_back(std::move(a));
  r.alternatives.clear();
  if (r.accepted) pool.push_back(std::move(r));
  if (pool.empty()) return r;
  std::stable_sort(pool.begin(), pool.end(),
                   [](const SeedResult& a, const SeedResult& b) { return a.winner < b.winner; });
  int best = -1;
  for (int i = 0; i < static_cast<int>(pool.size()); ++i) {
    Oriented o = OrientFarthest(pool[i].shape, landmarks, set_normalized);
    if (best < 0 || o.distance > oriented->distance) {
      best = i;
      *oriented = std::move(o);
    }
  }
  SeedResult chosen = std::move(pool[best]);
  chosen.timings = timings;
  return chosen;
}

void WriteSeedResult(const SeedResult& r, ByteWriter* out) {
  out->Put<char>(r.accepted);
  out->Put<char>(r.projected);
  out->Put<int32_t>(static_cast<int32_t>(r.outcome));
  out->PutStatus(r.status);
  out->PutMatrix(r.shape);
  out->PutMatrix(r.code);
  out->PutMatrix(r.eigenvalues);
  for (double v : {r.alpha, r.predicted_energy, r.energy_before, r.energy_after}) out->Put(v);
  out->Put<int32_t>(r.halvings);
  out->Put<int32_t>(r.winner);
  const SeedTimings& t = r.timings;
  for (double v : {t.encode, t.hessian, t.eigen, t.decode, t.mmr, t.projection}) out->Put(v);
  out->Put<int32_t>(static_cast<int32_t>(r.alternatives.size()));
  for (const SeedResult& a : r.alternatives) WriteSeedResult(a, out);
}

bool ReadSeedResult(ByteReader* in, SeedResult* r) {
  char accepted = 0, projected = 0;
  int32_t outcome = 0, halvings = 0, winner = 0;
  if (!in->Get(&accepted) || !in->Get(&projected) || !in->Get(&outcome) ||
      !in->GetStatus(&r->status) || !in->GetMatrix(&r->shape) || !in->GetMatrix(&r->code) ||
      !in->GetMatrix(&r->eigenvalues))
    return false;
  for (double* v : {&r->alpha, &r->predicted_energy, &r->energy_before, &r->energy_after})
    if (!in->Get(v)) return false;
  if (!in->Get(&halvings) || !in->Get(&winner)) return false;
  SeedTimings& t = r->timings;
  for (double* v : {&t.encode, &t.hessian, &t.eigen, &t.decode, &t.mmr, &t.projection})
    if (!in->Get(v)) return false;
  if (outcome < 0 || outcome > static_cast<int32_t>(ProjectionOutcome::kFailed)) return false;
  r->accepted = accepted != 0;
  r->projected = projected != 0;
  r->outcome = static_cast<ProjectionOutcome>(outcome);
  r->halvings = halvings;
  r->winner = winner;
  int32_t alternatives = 0;
  // A seed has at most s − 1 alternatives, and they have none of their own.
  if (!in->Get(&alternatives) || alternatives < 0 || alternatives > AugmentOptions::kMaxSamples)
    return false;
  r->alternatives.resize(alternatives);
  for (SeedResult& a : r->alternatives)
    if (!ReadSeedResult(in, &a) || !a.alternatives.empty()) return false;
  return true;
}

AugmentOptions InRelativeUnits(const AugmentOptions& options, const MatrixX3d& W,
                               const MatrixX3i& F) {
  AugmentOptions o = options;
  if (options.threshold_units == ThresholdUnits::kRelative) return o;
  const double f = 1.0 / PaperEnergyScale(W, F);  // relative energy per unit of the paper's
  for (double* t : {&o.delta, &o.max_step_energy, &o.step_energy, &o.tolerance, &o.reject}) *t *= f;
  o.threshold_units = ThresholdUnits::kRelative;
  return o;
}

SeedResult ExploreSeed(const ShapeVae& vae, const MatrixX3d& W, const CosineSet& set,
                       const AugmentOptions& options_in, uint64_t rng_seed) {
  const AugmentOptions options = InRelativeUnits(options_in, W, vae.faces());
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
  const bool metric = options.directions == DirectionMode::kMetric;
  Eigen::MatrixXd G;
  const Eigen::MatrixXd H = vae.LatentHessian(code, WeightType::kCotangentClamped,
                                              metric ? &G : nullptr, options.jacobian_step);
  r.timings.hessian = Since(t);
  t = Clock::now();
  Result<LatentModes> modes = metric ? SmallestMetricModes(H, G, options.eigen_directions)
                                     : SmallestModes(H, options.eigen_directions);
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
    // The energy rule starts its search where the quadratic model spends the whole budget.
    const double delta =
        options.step_rule == StepRule::kEnergy ? options.step_energy : options.delta;
    steps.push_back(EnergyBoundedStep(*modes, beta, delta, options.alpha_max));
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
  // Only the step rules that measure candidates need the seed's energy (built once per seed).
  const bool measures = options.step_rule == StepRule::kEnergy || options.max_step_energy > 0;
  const ArapEnergy energy = measures ? ArapEnergy(seed, vae.faces()) : ArapEnergy();
  // Decodes the candidates of the steps `which` at their current α into candidates and Z.
  auto redecode = [&](const std::vector<int>& which) -> Status {
    Eigen::MatrixXd Zh(which.size(), code.size());
    for (size_t h = 0; h < which.size(); ++h)
      Zh.row(h) = (code + steps[which[h]].alpha * steps[which[h]].direction).transpose();
    const std::vector<MatrixX3d> again = vae.DecodeNormalized(Zh);
    for (size_t h = 0; h < which.size(); ++h) {
      if (!again[h].allFinite()) return Status(StatusCode::kNumericalError, "decoded NaN/Inf");
      candidates[which[h]] = make_candidate(again[h]);
      Z.row(which[h]) = Zh.row(h);
    }
    return Status::Ok();
  };
  if (options.step_rule == StepRule::kEnergy) {
    // Per step: lo the largest α known within the budget (0: none yet), hi the smallest known
    // above it (0: none). Double from the quadratic guess until bracketed or at the cap, then
    // bisect; each pass decodes the unfinished steps in one batch. The step ends at lo.
    std::vector<double> lo(s, 0.0), hi(s, 0.0);
    std::vector<char> done(s, 0);
    for (int pass = 0; pass < options.step_evaluations; ++pass) {
      std::vector<int> next;
      for (int j = 0; j < s; ++j) {
        if (done[j]) continue;
        ++halvings[j];
        const double e = energy.RelativeValue(candidates[j]);
        const double a = steps[j].alpha;
        (e <= options.step_energy ? lo[j] : hi[j]) = a;
        double na;
        if (hi[j] == 0.0) {
          if (a >= options.alpha_max) {  // the whole capped step is within the budget
            done[j] = 1;
            continue;
          }
          na = std::min(2.0 * a, options.alpha_max);
        } else {
          na = 0.5 * (lo[j] + hi[j]);
        }
        if (pass + 1 == options.step_evaluations) continue;  // no decode left for it
        steps[j].alpha = na;
        next.push_back(j);
      }
      if (next.empty()) break;
      const Status st = redecode(next);
      if (!st.ok()) return fail(st);
    }
    std::vector<int> back;  // steps whose last decode is not their final α
    for (int j = 0; j < s; ++j) {
      const double final_alpha = lo[j] > 0.0 ? lo[j] : steps[j].alpha;  // none within: the smallest
      steps[j].capped = final_alpha >= options.alpha_max;
      steps[j].predicted_energy *= (final_alpha * final_alpha) / (steps[j].alpha * steps[j].alpha);
      if (steps[j].alpha != final_alpha) {
        steps[j].alpha = final_alpha;
        back.push_back(j);
      }
    }
    if (!back.empty()) {
      const Status st = redecode(back);
      if (!st.ok()) return fail(st);
    }
  } else if (options.max_step_energy > 0) {
    for (int round = 0; round < options.max_halvings; ++round) {
      std::vector<int> high;
      for (int j = 0; j < s; ++j)
        if (energy.RelativeValue(candidates[j]) > options.max_step_energy) high.push_back(j);
      if (high.empty()) break;
      for (int j : high) {
        LatentStep& st = steps[j];
        st.alpha *= 0.5;
        st.predicted_energy *= 0.25;
        st.capped = false;
        ++halvings[j];
      }
      const Status st = redecode(high);
      if (!st.ok()) return fail(st);
    }
  }
  r.timings.decode = Since(t);

  // (ii) MMR against the current set, in the model's space.
  t = Clock::now();
  r.winner = MmrSelect(candidates, seed, set, options.mmr_gamma);
  r.timings.mmr = Since(t);

  // (iii) projection onto E_rel(· | W) ≤ τ of candidate j into `out` (its step's fields too).
  t = Clock::now();
  Result<ProjectionOptions> popts = ProjectionOptionsFor(options);
  if (!popts.ok()) return fail(popts.status());
  auto project = [&](int j, SeedResult* out) {
    out->winner = j;
    out->code = Z.row(j).transpose();
    out->alpha = steps[j].alpha;
    out->halvings = halvings[j];
    out->predicted_energy = steps[j].predicted_energy;
    const MatrixX3d candidate = norm.Inverse(candidates[j]);
    if (!options.project) {  // the paper's "+perturb" ablations: the candidate as it is
      out->projected = false;
      out->shape = candidate;
      out->energy_before = out->energy_after = ArapEnergy(W, vae.faces()).RelativeValue(candidate);
      out->accepted = std::isfinite(out->energy_before);
      out->outcome =
          out->accepted ? ProjectionOutcome::kAlreadyFeasible : ProjectionOutcome::kFailed;
      return;
    }
    ProjectionReport p = ProjectShape(W, vae.faces(), candidate, &out->shape, *popts);
    out->outcome = p.outcome;
    out->status = p.status;
    out->energy_before = p.energy_before;
    out->energy_after = p.energy_after;
    out->accepted = p.outcome == ProjectionOutcome::kProjected ||
                    p.outcome == ProjectionOutcome::kAlreadyFeasible;
    if (!out->accepted) out->shape.resize(0, 3);
  };
  project(r.winner, &r);
  if (options.selection == CandidateSelection::kFarthest) {
    // The committer chooses among every accepted candidate (CandidateSelection::kFarthest).
    for (int j = 0; j < s; ++j) {
      if (j == r.winner) continue;
      SeedResult other;
      other.eigenvalues = r.eigenvalues;
      project(j, &other);
      if (other.accepted) r.alternatives.push_back(std::move(other));
    }
  }
  r.timings.projection = Since(t);
  return r;
}

}  // namespace glass
