// One seed of GLASS exploration: eigen-directions, the energy-bounded step, MMR, and the
// projection's accept/reject decision on a real (small, trained) VAE.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <random>

#include "augment/explore.h"
#include "eval/metrics.h"
#include "io/normalization.h"
#include "solvers/arap_energy.h"
#include "test_util.h"
#include "vae_test_util.h"

namespace glass {
namespace {

// A random K×K symmetric matrix Q diag(values) Qᵀ with a seeded orthogonal Q.
Eigen::MatrixXd Symmetric(const Eigen::VectorXd& values, unsigned seed, Eigen::MatrixXd* Q_out) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  Eigen::MatrixXd A(values.size(), values.size());
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = n(rng);
  const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(A).householderQ();
  if (Q_out) *Q_out = Q;
  return Q * values.asDiagonal() * Q.transpose();
}

TEST(SmallestModes, ReturnsTheKSmallestEigenpairsAscending) {
  Eigen::VectorXd values(6);
  values << 5.0, 0.3, 2.0, 0.01, 7.0, 0.1;
  const Eigen::MatrixXd H = Symmetric(values, 3, nullptr);
  Result<LatentModes> m = SmallestModes(H, 3);
  ASSERT_TRUE(m.ok()) << m.status().message();
  ASSERT_EQ(m->values.size(), 3);
  EXPECT_NEAR(m->values(0), 0.01, 1e-13);
  EXPECT_NEAR(m->values(1), 0.1, 1e-13);
  EXPECT_NEAR(m->values(2), 0.3, 1e-13);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR((H * m->vectors.col(i) - m->values(i) * m->vectors.col(i)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(m->vectors.col(i).norm(), 1.0, 1e-13);
  }
}

TEST(SmallestModes, RejectsBadInput) {
  EXPECT_FALSE(SmallestModes(Eigen::MatrixXd::Identity(3, 4), 1).ok());
  EXPECT_FALSE(SmallestModes(Eigen::MatrixXd::Identity(3, 3), 0).ok());
  EXPECT_FALSE(SmallestModes(Eigen::MatrixXd::Identity(3, 3), 4).ok());
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
  H(1, 1) = NAN;
  Result<LatentModes> m = SmallestModes(H, 1);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kNumericalError);
}

TEST(SmallestMetricModes, SolvesTheGeneralisedProblemWithMetricNormalVectors) {
  // H = diag(4, 2, 9), G = diag(4, 1, 1): λ = 1, 2, 9 with u = e₀/2, e₁, e₂.
  const Eigen::Vector3d h(4.0, 2.0, 9.0), g(4.0, 1.0, 1.0);
  Result<LatentModes> m = SmallestMetricModes(h.asDiagonal(), g.asDiagonal(), 2);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_TRUE(m->metric);
  // The ridge 1e-10·tr(G)/K = 2e-10 perturbs G, hence λ and u, by ~1e-10 relative.
  EXPECT_NEAR(m->values(0), 1.0, 1e-9);
  EXPECT_NEAR(m->values(1), 2.0, 1e-9);
  EXPECT_NEAR(std::abs(m->vectors(0, 0)), 0.5, 1e-9);
  EXPECT_NEAR(std::abs(m->vectors(1, 1)), 1.0, 1e-9);
  // On random matrices: H u = λ G u and UᵀGU = I.
  Eigen::VectorXd hv(6), gv(6);
  hv << 5.0, 0.3, 2.0, 0.01, 7.0, 0.1;
  gv << 1.0, 2.0, 0.5, 3.0, 0.2, 1.5;
  const Eigen::MatrixXd H = Symmetric(hv, 3, nullptr), G = Symmetric(gv, 4, nullptr);
  m = SmallestMetricModes(H, G, 3);
  ASSERT_TRUE(m.ok());
  const Eigen::MatrixXd& U = m->vectors;
  EXPECT_NEAR((U.transpose() * G * U - Eigen::MatrixXd::Identity(3, 3)).norm(), 0.0, 1e-8);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR((H * U.col(i) - m->values(i) * G * U.col(i)).norm(), 0.0, 1e-8);
  EXPECT_LE(m->values(0), m->values(1));
  // A latent direction the decoder ignores (G singular) is the stiffest, not the softest.
  Eigen::Vector3d g0(1.0, 0.0, 1.0);
  m = SmallestMetricModes(Eigen::Vector3d(1.0, 1e-6, 2.0).asDiagonal(), g0.asDiagonal(), 1);
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_NEAR(m->values(0), 1.0, 1e-9);
}

TEST(SmallestMetricModes, RejectsBadInput) {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(3, 3);
  EXPECT_FALSE(SmallestMetricModes(I, Eigen::MatrixXd::Identity(4, 4), 1).ok());
  EXPECT_FALSE(SmallestMetricModes(I, I, 0).ok());
  Eigen::MatrixXd G = I;
  G(2, 2) = NAN;
  Result<LatentModes> m = SmallestMetricModes(I, G, 1);
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kNumericalError);
}

TEST(EnergyBoundedStep, MetricModesGiveTheSameRuleInShapeUnits) {
  // With G-orthonormal modes the predicted change of the returned latent step is still δ, and
  // the step moves the shape (to first order) by sqrt(2δ/Σβ̂²λ) in G's metric.
  Eigen::VectorXd hv(4), gv(4);
  hv << 0.2, 1.0, 3.0, 0.05;
  gv << 0.5, 2.0, 1.0, 0.01;
  const Eigen::MatrixXd H = Symmetric(hv, 21, nullptr), G = Symmetric(gv, 22, nullptr);
  const LatentModes modes = *SmallestMetricModes(H, G, 2);
  Eigen::VectorXd beta(2);
  beta << 0.6, -0.8;
  const double delta = 1e-3;
  const LatentStep s = EnergyBoundedStep(modes, beta, delta, 100.0);
  EXPECT_NEAR(s.direction.norm(), 1.0, 1e-14);
  const Eigen::VectorXd step = s.alpha * s.direction;
  EXPECT_NEAR(0.5 * step.dot(H * step), delta, 1e-12);
  EXPECT_NEAR(s.predicted_energy, delta, 1e-12);
  const double curvature = beta.cwiseAbs2().dot(modes.values);  // β is already unit
  EXPECT_NEAR(std::sqrt(step.dot(G * step)), std::sqrt(2 * delta / curvature), 1e-10);
  // The cap applies to the latent length.
  const LatentStep c = EnergyBoundedStep(modes, beta, delta, 0.01);
  EXPECT_TRUE(c.capped);
  EXPECT_EQ(c.alpha, 0.01);
}

TEST(EnergyBoundedStep, RealisedEnergyChangeMatchesDeltaToSecondOrder) {
  // f(z) = ½ zᵀHz + c Σ z_i³ around l = 0: H is its exact Hessian there, and the realised change
  // of a step with predicted change δ differs from δ by O(α³) = O(δ^{3/2}).
  const int K = 8;
  Eigen::VectorXd values(K);
  values << 0.02, 0.05, 0.1, 0.3, 1.0, 2.0, 4.0, 8.0;
  const Eigen::MatrixXd H = Symmetric(values, 11, nullptr);
  auto f = [&](const Eigen::VectorXd& z) {
    return 0.5 * z.dot(H * z) + 0.3 * z.array().cube().sum();
  };
  const LatentModes modes = *SmallestModes(H, 4);
  Eigen::VectorXd beta(4);
  beta << 0.3, -1.2, 0.7, 0.4;
  double previous_error = 0;
  for (double delta : {1e-2, 1e-4, 1e-6}) {
    const LatentStep s = EnergyBoundedStep(modes, beta, delta, 100.0);
    EXPECT_FALSE(s.capped);
    EXPECT_NEAR(s.direction.norm(), 1.0, 1e-14);
    EXPECT_NEAR(s.predicted_energy, delta, 1e-15 * delta / 1e-6);
    // The direction lies in the span of the 4 smallest modes: H d has no component outside.
    EXPECT_NEAR((modes.vectors * (modes.vectors.transpose() * s.direction) - s.direction).norm(),
                0.0, 1e-13);
    const double realised = f(s.alpha * s.direction) - f(Eigen::VectorXd::Zero(K));
    const double error = std::abs(realised - delta) / delta;
    // Relative error O(δ^{1/2}): ×100 smaller δ, ×10 smaller error (allow a little slack).
    if (previous_error > 0) {
      EXPECT_LT(error, previous_error / 8.0);
    }
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-2);
}

TEST(EnergyBoundedStep, ExactOnAQuadraticAndCappedWhereFlat) {
  Eigen::VectorXd values(3);
  values << 1e-3, 0.5, 2.0;
  const Eigen::MatrixXd H = Symmetric(values, 5, nullptr);
  const LatentModes modes = *SmallestModes(H, 2);
  Eigen::VectorXd beta(2);
  beta << 2.0, -1.0;
  const LatentStep s = EnergyBoundedStep(modes, beta, 1e-3, 10.0);
  // ½ (αd)ᵀH(αd) is δ exactly: no factor 2 (the authors' half-Hessian Q would give 2δ).
  EXPECT_NEAR(0.5 * s.alpha * s.alpha * s.direction.dot(H * s.direction), 1e-3, 1e-15);
  EXPECT_NEAR(s.beta.norm(), 1.0, 1e-15);
  // Along the flat mode alone α would be sqrt(2) > alpha_max: capped.
  Eigen::VectorXd flat(2);
  flat << 1.0, 0.0;
  const LatentStep c = EnergyBoundedStep(modes, flat, 1e-3, 0.5);
  EXPECT_TRUE(c.capped);
  EXPECT_EQ(c.alpha, 0.5);
  EXPECT_NEAR(c.predicted_energy, 0.5 * 0.25 * 1e-3, 1e-15);
  // Non-positive curvature (numerical noise on a PSD matrix) caps too.
  LatentModes negative = modes;
  negative.values(0) = -1e-9;
  EXPECT_TRUE(EnergyBoundedStep(negative, flat, 1e-3, 2.0).capped);
}

MatrixX3d Shape(std::initializer_list<double> xyz) {
  MatrixX3d X(static_cast<Eigen::Index>(xyz.size() / 3), 3);
  std::copy(xyz.begin(), xyz.end(), X.data());
  return X;
}

// A rows×3 shape of standard normal coordinates from `rng`.
MatrixX3d RandomShape(int rows, std::mt19937* rng) {
  std::normal_distribution<double> n;
  MatrixX3d X(rows, 3);
  for (Eigen::Index i = 0; i < X.size(); ++i) X.data()[i] = n(*rng);
  return X;
}

TEST(CosineSet, MaxCosineMatchesBruteForceAcrossGrowth) {
  std::mt19937 rng(17);
  auto random_shape = [&] { return RandomShape(5, &rng); };
  CosineSet set(5);
  std::vector<MatrixX3d> members;
  EXPECT_EQ(set.MaxCosine({random_shape()})(0), -1.0);  // empty set
  for (int i = 0; i < 40; ++i) {                        // beyond the initial capacity of 16
    members.push_back(random_shape());
    set.Add(members.back());
  }
  EXPECT_EQ(set.size(), 40);
  std::vector<MatrixX3d> queries = {random_shape(), random_shape(), members[23] * 2.5};
  const Eigen::VectorXd got = set.MaxCosine(queries);
  for (size_t q = 0; q < queries.size(); ++q) {
    double best = -1;
    for (const MatrixX3d& m : members) best = std::max(best, ShapeCosine(queries[q], m));
    EXPECT_NEAR(got(q), best, 1e-14);
  }
  EXPECT_NEAR(got(2), 1.0, 1e-14);  // a scaled member is as similar as it gets
}

TEST(MmrSelect, PicksTheNovelCandidateAndFollowsGamma) {
  // Flattened coordinates in 3D (one vertex): seed W = e_x, the set {W, A = e_y}.
  const MatrixX3d W = Shape({1, 0, 0}), A = Shape({0, 1, 0});
  CosineSet set(1);
  set.Add(W);
  set.Add(A);
  const std::vector<MatrixX3d> candidates = {
      Shape({0.1, 1, 0}),    // nearly A: redundant
      Shape({0.6, 0, 0.8}),  // between W and the unexplored z direction
      Shape({1, 0.05, 0}),   // nearly W
  };
  Eigen::VectorXd scores;
  EXPECT_EQ(MmrSelect(candidates, W, set, 0.1, &scores), 1);
  // Score of candidate 1 by hand: cos to W 0.6, max over the set 0.6.
  EXPECT_NEAR(scores(1), 0.1 * 0.6 - 0.9 * 0.6, 1e-15);
  const double c0 = 1.0 / std::sqrt(1.01);  // candidate 0 vs A
  EXPECT_NEAR(scores(0), 0.1 * 0.1 / std::sqrt(1.01) - 0.9 * c0, 1e-15);
  // γ = 1: similarity to the seed only.
  EXPECT_EQ(MmrSelect(candidates, W, set, 1.0), 2);
}

TEST(MixSeed, DistinctStreamsForNeighbouringIndices) {
  EXPECT_EQ(MixSeed(1, 2, 3), MixSeed(1, 2, 3));
  EXPECT_NE(MixSeed(1, 2, 3), MixSeed(1, 3, 2));
  EXPECT_NE(MixSeed(1, 2, 3), MixSeed(2, 2, 3));
  EXPECT_NE(MixSeed(0, 0, 0), MixSeed(0, 0, 1));
}

// A small VAE trained on three bent tubes (seeded): the exploration tests run on it.
using TrainedModel = test::TrainedTube;
const TrainedModel& Model() {
  static const TrainedModel m = test::TrainTubeVae({0.0, 0.4, 0.8}, 6, 300, 3, 4);
  return m;
}

// The MMR set of the model's training poses, and options for its K = 6.
CosineSet TrainingSet(const TrainedModel& m) {
  CosineSet set(80);
  for (const MatrixX3d& P : m.poses) set.Add(m.vae.normalization().Apply(P));
  return set;
}

// The paper's rule (quadratic α, Hessian eigenvectors, MMR) in relative units; tests of the energy
// rule, metric directions and paper units set those explicitly.
AugmentOptions SmallOptions() {
  AugmentOptions o;
  o.eigen_directions = 3;
  o.threshold_units = ThresholdUnits::kRelative;
  o.step_rule = StepRule::kQuadratic;
  o.directions = DirectionMode::kHessian;
  o.selection = CandidateSelection::kMmr;
  o.tolerance = 1e-5;
  o.reject = 1e-3;
  return o;
}

TEST(InRelativeUnits, ConvertsEveryThresholdByTheSeedsUniformStrainRatio) {
  const TrainedModel& m = Model();
  AugmentOptions o;
  o.threshold_units = ThresholdUnits::kPaper;
  const AugmentOptions r = InRelativeUnits(o, m.poses[1], m.F);
  const double f = 1.0 / PaperEnergyScale(m.poses[1], m.F);
  EXPECT_GT(f, 1.0);  // the paper's energy is the smaller at this resolution
  EXPECT_EQ(r.threshold_units, ThresholdUnits::kRelative);
  EXPECT_DOUBLE_EQ(r.tolerance, f * o.tolerance);
  EXPECT_DOUBLE_EQ(r.reject, f * o.reject);
  EXPECT_DOUBLE_EQ(r.step_energy, f * o.step_energy);
  EXPECT_DOUBLE_EQ(r.delta, f * o.delta);
  EXPECT_DOUBLE_EQ(r.max_step_energy, f * o.max_step_energy);
  o.threshold_units = ThresholdUnits::kRelative;
  EXPECT_EQ(InRelativeUnits(o, m.poses[1], m.F).tolerance, o.tolerance);
  // The defaults explore in paper units: an accepted shape is within the converted tolerance.
  AugmentOptions d;
  d.eigen_directions = 3;
  const SeedResult s = ExploreSeed(m.vae, m.poses[1], TrainingSet(m), d, MixSeed(4, 1));
  ASSERT_TRUE(s.accepted) << s.status.message();
  const ArapEnergy e(m.poses[1], m.F);
  EXPECT_LE(e.RelativeValue(s.shape), InRelativeUnits(d, m.poses[1], m.F).tolerance * (1 + 1e-9));
  EXPECT_GT(e.RelativeValue(s.shape), o.tolerance);  // looser than the same number in relative
}

TEST(ExploreSeed, AcceptedShapesAreBelowTheToleranceAndDeterministic) {
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  AugmentOptions o = SmallOptions();
  o.delta = 1e-5;
  int accepted = 0;
  for (int seed = 0; seed < 3; ++seed) {
    const MatrixX3d& W = m.poses[seed];
    const SeedResult r = ExploreSeed(m.vae, W, set, o, MixSeed(1, seed));
    ASSERT_NE(r.outcome, ProjectionOutcome::kFailed) << r.status.message();
    EXPECT_EQ(r.eigenvalues.size(), 3);
    EXPECT_LE(r.eigenvalues(0), r.eigenvalues(1));
    EXPECT_EQ(r.code.size(), 6);
    EXPECT_GT(r.alpha, 0.0);
    EXPECT_LE(r.alpha, o.alpha_max);
    if (!r.accepted) continue;
    ++accepted;
    const ArapEnergy e(W, m.F);
    EXPECT_LE(e.RelativeValue(r.shape), o.tolerance * (1 + 1e-9));
    EXPECT_NEAR(e.RelativeValue(r.shape), r.energy_after, 1e-12);
    EXPECT_GT((r.shape - W).norm(), 0.0);  // a new shape, not the seed
    // Same generator seed, same result, bit for bit.
    const SeedResult again = ExploreSeed(m.vae, W, set, o, MixSeed(1, seed));
    EXPECT_EQ(again.shape, r.shape);
    EXPECT_EQ(again.code, r.code);
    EXPECT_NE(ExploreSeed(m.vae, W, set, o, MixSeed(2, seed)).code, r.code);
  }
  EXPECT_GE(accepted, 2);
}

TEST(ExploreSeed, CandidatesAboveTheRejectThresholdAreNotKept) {
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  AugmentOptions o = SmallOptions();
  o.delta = 1e-4;
  o.tolerance = 1e-12;
  o.reject = 1e-12;  // every real step is above it
  const SeedResult r = ExploreSeed(m.vae, m.poses[1], set, o, MixSeed(1, 1));
  EXPECT_EQ(r.outcome, ProjectionOutcome::kRejected);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.shape.rows(), 0);
  EXPECT_GT(r.energy_before, o.reject);
}

TEST(ExploreSeed, WithoutProjectionTheCandidateIsKeptAsItIs) {
  // The "+perturb" ablation: the same step, no projection; the shape is the projected one's
  // starting point, its energy reported before and after alike.
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  AugmentOptions o = SmallOptions();
  o.delta = 1e-4;
  o.max_step_energy = 0;
  const SeedResult projected = ExploreSeed(m.vae, m.poses[0], set, o, MixSeed(9, 0));
  o.project = false;
  const SeedResult kept = ExploreSeed(m.vae, m.poses[0], set, o, MixSeed(9, 0));
  EXPECT_TRUE(kept.accepted);
  EXPECT_FALSE(kept.projected);
  EXPECT_EQ(kept.code, projected.code);
  EXPECT_EQ(kept.energy_before, projected.energy_before);
  EXPECT_EQ(kept.energy_after, kept.energy_before);
  const ArapEnergy e(m.poses[0], m.F);
  EXPECT_NEAR(e.RelativeValue(kept.shape), kept.energy_before, 1e-12);
  if (projected.accepted && projected.outcome == ProjectionOutcome::kProjected) {
    EXPECT_GT(kept.energy_before, o.tolerance);
    EXPECT_LT(projected.energy_after, kept.energy_after);
  }
}

TEST(ExploreSeed, EnergyRuleSpendsTheBudgetWithoutExceedingIt) {
  // The realised energy of the winner before projection is at most step_energy and, unless its
  // step reached alpha_max, within the bisection's resolution of it (a few halvings of an
  // interval that starts at a factor 2: energy ∝ α² near the seed, so ≥ budget/2 is generous).
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  for (DirectionMode dirs : {DirectionMode::kHessian, DirectionMode::kMetric}) {
    AugmentOptions o = SmallOptions();
    o.step_rule = StepRule::kEnergy;
    o.directions = dirs;
    o.step_energy = 2e-4;
    o.tolerance = 1e-5;
    o.reject = 1.0;
    for (int seed = 0; seed < 3; ++seed) {
      const SeedResult r = ExploreSeed(m.vae, m.poses[seed], set, o, MixSeed(3, seed));
      ASSERT_NE(r.outcome, ProjectionOutcome::kFailed) << r.status.message();
      EXPECT_LE(r.energy_before, o.step_energy * (1 + 1e-9)) << seed;
      EXPECT_GT(r.halvings, 1) << seed;  // the search decoded more than the first guess
      EXPECT_LE(r.halvings, o.step_evaluations) << seed;
      if (r.alpha < o.alpha_max) {
        EXPECT_GT(r.energy_before, 0.5 * o.step_energy) << seed;
      }
      // The code is the step that was measured: decode it again, same candidate energy.
      const SeedResult again = ExploreSeed(m.vae, m.poses[seed], set, o, MixSeed(3, seed));
      EXPECT_EQ(again.code, r.code);
      EXPECT_EQ(again.energy_before, r.energy_before);
    }
  }
}

TEST(ExploreSeed, MetricDirectionsMoveTheShapeFurtherForTheSameEnergy) {
  // Least energy per unit of displacement: at one energy budget the accepted shapes move at
  // least as far from the seed as with the Hessian's own smallest eigenvectors (summed over
  // seeds and draws so that one lucky draw cannot decide it).
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  double moved[2] = {0, 0};
  for (int d = 0; d < 2; ++d) {
    AugmentOptions o = SmallOptions();
    o.step_rule = StepRule::kEnergy;
    o.directions = d ? DirectionMode::kMetric : DirectionMode::kHessian;
    o.step_energy = 2e-4;
    o.project = false;
    for (int seed = 0; seed < 3; ++seed)
      for (int draw = 0; draw < 3; ++draw) {
        const SeedResult r = ExploreSeed(m.vae, m.poses[seed], set, o, MixSeed(draw, seed));
        ASSERT_TRUE(r.accepted) << r.status.message();
        moved[d] += (r.shape - m.poses[seed]).norm();
      }
  }
  EXPECT_GT(moved[1], moved[0]);
}

TEST(ExploreSeed, ResidualCandidatesCancelTheReconstructionError) {
  // The decoded candidate carries E(D(l) | W); the residual one only the step's own energy.
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  AugmentOptions o = SmallOptions();
  o.delta = 1e-6;
  o.reject = 1.0;
  o.samples = 1;          // one candidate: MMR cannot pick differently for the two modes
  o.max_step_energy = 0;  // the same steps for both
  o.candidates = CandidateMode::kDecoded;
  const SeedResult decoded = ExploreSeed(m.vae, m.poses[2], set, o, MixSeed(5, 2));
  o.candidates = CandidateMode::kResidual;
  const SeedResult residual = ExploreSeed(m.vae, m.poses[2], set, o, MixSeed(5, 2));
  const ArapEnergy e(m.poses[2], m.F);
  const double reconstruction =
      e.RelativeValue(m.vae.Decode(m.vae.Encode({m.poses[2]})->row(0))[0]);
  EXPECT_GT(reconstruction, 10 * o.delta);
  EXPECT_GT(decoded.energy_before, 0.5 * reconstruction);
  // The residual candidate's energy is the step's: δ to second order (generous factor 3).
  EXPECT_LT(residual.energy_before, 3 * o.delta);
  EXPECT_EQ(decoded.code, residual.code);  // same steps, only the candidate differs
}

TEST(ExploreSeed, FarthestSelectionProjectsEveryCandidateAndKeepsTheMmrWinnerFirst) {
  const TrainedModel& m = Model();
  const CosineSet set = TrainingSet(m);
  AugmentOptions o = SmallOptions();
  o.delta = 1e-5;
  o.samples = 4;
  const SeedResult mmr = ExploreSeed(m.vae, m.poses[1], set, o, MixSeed(1, 1));
  ASSERT_TRUE(mmr.accepted) << mmr.status.message();
  EXPECT_TRUE(mmr.alternatives.empty());  // mmr projects only its winner
  o.selection = CandidateSelection::kFarthest;
  const SeedResult r = ExploreSeed(m.vae, m.poses[1], set, o, MixSeed(1, 1));
  // The same draws: the MMR winner is the result itself, the other accepted candidates follow.
  EXPECT_EQ(r.shape, mmr.shape);
  EXPECT_EQ(r.winner, mmr.winner);
  EXPECT_EQ(r.alternatives.size(), 3u);
  const ArapEnergy e(m.poses[1], m.F);
  std::vector<int> seen = {r.winner};
  for (const SeedResult& a : r.alternatives) {
    ASSERT_TRUE(a.accepted);
    EXPECT_TRUE(a.alternatives.empty());
    EXPECT_LE(e.RelativeValue(a.shape), o.tolerance * (1 + 1e-9));
    EXPECT_NEAR(e.RelativeValue(a.shape), a.energy_after, 1e-12);
    EXPECT_GT((a.shape - r.shape).norm(), 0.0);  // another candidate, not a copy
    EXPECT_EQ(a.eigenvalues, r.eigenvalues);
    seen.push_back(a.winner);
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3}));
}

// A result of candidate `index` whose shape is X (accepted) or none (rejected).
SeedResult CandidateAt(int index, const MatrixX3d& X, bool accepted = true) {
  SeedResult r;
  r.winner = index;
  r.accepted = accepted;
  r.outcome = accepted ? ProjectionOutcome::kProjected : ProjectionOutcome::kRejected;
  if (accepted) r.shape = X;
  r.code = Eigen::VectorXd::Constant(2, index);
  return r;
}

TEST(FarthestCandidate, PicksTheAcceptedCandidateFarthestFromTheSetInItsBestOrientation) {
  std::mt19937 rng(3);
  auto random_shape = [&] { return RandomShape(30, &rng); };
  const MatrixX3d A = random_shape(), B = random_shape(), C = random_shape();
  // The set holds A and a slightly moved B: C is the novel one.
  const std::vector<MatrixX3d> set = NormalizeEach({A, MatrixX3d(B + 0.01 * random_shape())});
  SeedResult r = CandidateAt(1, A);  // the MMR winner, here a copy of the set's first shape
  r.timings.projection = 0.5;
  r.alternatives = {CandidateAt(0, B), CandidateAt(2, C)};
  Oriented o;
  const SeedResult chosen = FarthestCandidate(r, {}, set, &o);
  EXPECT_EQ(chosen.winner, 2);
  EXPECT_EQ(chosen.shape, C);  // as explored: the pose is in `o`
  EXPECT_EQ(chosen.code, r.alternatives[1].code);
  EXPECT_TRUE(chosen.alternatives.empty());
  EXPECT_EQ(chosen.timings.projection, 0.5);  // the seed's timings
  EXPECT_EQ(o.landmark, -1);
  EXPECT_EQ(o.shape, C);
  const std::vector<double> d = NearestDistances(NormalizeEach({A, B, C}), set);
  EXPECT_DOUBLE_EQ(o.distance, d[2]);
  EXPECT_GT(d[2], d[1]);
  // A rejected candidate never joins, however far it would be.
  r.alternatives[1] = CandidateAt(2, C, false);
  EXPECT_EQ(FarthestCandidate(r, {}, set, &o).winner, 0);
  // Nothing accepted: the seed's own result, rejected.
  SeedResult none = CandidateAt(1, A, false);
  none.alternatives = {CandidateAt(0, B, false)};
  const SeedResult left = FarthestCandidate(none, {}, set, &o);
  EXPECT_FALSE(left.accepted);
  EXPECT_EQ(left.winner, 1);
  EXPECT_TRUE(left.alternatives.empty());
  // Equal distances: the lower candidate index.
  SeedResult tie = CandidateAt(3, C);
  tie.alternatives = {CandidateAt(1, C)};
  EXPECT_EQ(FarthestCandidate(tie, {}, set, &o).winner, 1);
  // With landmarks, each candidate counts in its farthest orientation: B turned onto a landmark
  // far from the set's orientations beats C as it is.
  const Eigen::Matrix3d Q = Eigen::AngleAxisd(2.5, Eigen::Vector3d(0, 0, 1)).toRotationMatrix();
  const MatrixX3d L = C * Q.transpose() * 3.0;
  SeedResult turn = CandidateAt(0, B);
  turn.alternatives = {CandidateAt(1, C)};
  const std::vector<MatrixX3d> with_c = NormalizeEach({A, B, C});
  const SeedResult picked = FarthestCandidate(turn, {L}, with_c, &o);
  const Oriented b = OrientFarthest(B, {L}, with_c), c = OrientFarthest(C, {L}, with_c);
  EXPECT_EQ(picked.winner, b.distance >= c.distance ? 0 : 1);
  EXPECT_DOUBLE_EQ(o.distance, std::max(b.distance, c.distance));
  EXPECT_GT(o.distance, 0.0);
}

}  // namespace
}  // namespace glass

namespace glass {
namespace {

// The MPI message of a seed: every field back bit for bit; short or bad messages are refused.
TEST(SeedResultBytes, RoundTripBitForBitAndRefuseBadMessages) {
  SeedResult r;
  r.accepted = true;
  r.outcome = ProjectionOutcome::kProjected;
  r.status = Status(StatusCode::kNoConvergence, "slow");
  r.shape = MatrixX3d::Random(7, 3);
  r.code = Eigen::VectorXd::Random(4);
  r.eigenvalues = Eigen::VectorXd::Random(2);
  r.alpha = 0.1 + 1e-17;
  r.halvings = 3;
  r.predicted_energy = 1.0 / 3.0;
  r.energy_before = 2e-3;
  r.energy_after = 1e-3;
  r.winner = 5;
  r.timings.projection = 0.25;
  SeedResult other = r;
  other.shape = MatrixX3d::Random(7, 3);
  other.winner = 2;
  r.alternatives = {other};
  ByteWriter w;
  WriteSeedResult(r, &w);
  const std::string bytes = w.Take();
  ByteReader in(bytes);
  SeedResult b;
  ASSERT_TRUE(ReadSeedResult(&in, &b));
  EXPECT_TRUE(in.done());
  EXPECT_TRUE(b.accepted);
  EXPECT_EQ(b.outcome, r.outcome);
  EXPECT_EQ(b.status.code(), r.status.code());
  EXPECT_EQ(b.status.message(), "slow");
  EXPECT_EQ(b.shape, r.shape);
  EXPECT_EQ(b.code, r.code);
  EXPECT_EQ(b.eigenvalues, r.eigenvalues);
  EXPECT_EQ(b.alpha, r.alpha);
  EXPECT_EQ(b.predicted_energy, r.predicted_energy);
  EXPECT_EQ(b.halvings, 3);
  EXPECT_EQ(b.winner, 5);
  EXPECT_EQ(b.timings.projection, 0.25);
  ASSERT_EQ(b.alternatives.size(), 1u);
  EXPECT_EQ(b.alternatives[0].shape, other.shape);
  EXPECT_EQ(b.alternatives[0].winner, 2);
  for (size_t cut : {size_t{0}, size_t{5}, bytes.size() / 2, bytes.size() - 1}) {
    const std::string part = bytes.substr(0, cut);
    ByteReader t(part);
    SeedResult c;
    EXPECT_FALSE(ReadSeedResult(&t, &c)) << "cut at " << cut;
  }
  std::string bad = bytes;
  bad[2] = 99;  // outcome out of range
  ByteReader t(bad);
  EXPECT_FALSE(ReadSeedResult(&t, &b));
}

}  // namespace
}  // namespace glass
