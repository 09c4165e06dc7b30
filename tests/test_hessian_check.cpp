#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "shapes/primitives.h"
#include "solvers/constraints.h"
#include "solvers/hessian_check.h"
#include "solvers/newton.h"
#include "test_util.h"

namespace glass {
namespace {

// A slender tube (radius 0.15, length 4) with both end rings fixed, the far one moved along the
// axis by `shift` (negative: compression). Newton with the exact Hessian from the uniformly
// strained start keeps the 6-fold symmetry, so it converges to the straight stationary pose: a
// minimum under tension, a saddle under compression (the tube would rather buckle).
struct StraightTube {
  Mesh mesh;
  std::vector<int> fixed;
  MatrixX3d targets, X;
};

StraightTube SolveStraight(double shift) {
  StraightTube t;
  const int rings = 16, per = 6;
  const double length = 4.0;
  t.mesh = TubeMesh(rings, per, 0.15, length);
  const double zmin = t.mesh.V.col(2).minCoeff();
  t.X = t.mesh.V;
  for (int i = 0; i < t.X.rows(); ++i)
    t.X(i, 2) = zmin + (t.mesh.V(i, 2) - zmin) * (1.0 + shift / length);
  for (int j = 0; j < per; ++j) {
    t.fixed.push_back(j);
    t.fixed.push_back((rings - 1) * per + j);
  }
  t.targets.resize(t.fixed.size(), 3);
  for (size_t k = 0; k < t.fixed.size(); ++k) t.targets.row(k) = t.X.row(t.fixed[k]);
  Result<NewtonSolver> nt = NewtonSolver::Create(t.mesh.V, t.mesh.F, t.fixed);
  EXPECT_TRUE(nt.ok());
  NewtonOptions o;
  o.hessian = NewtonOptions::Hessian::kExact;
  o.local_global_burst = 0;  // local-global would leave the symmetric path
  o.tolerance = 1e-9;
  o.max_iterations = 60;
  const SolveReport r = nt->Solve(t.targets, &t.X, o);
  EXPECT_TRUE(r.status.ok()) << shift << ": " << r.status.message();
  return t;
}

std::vector<int> Free(const StraightTube& t) {
  const ArapEnergy E(t.mesh.V, t.mesh.F);
  return ConstraintSet::Build(E.topology(), t.fixed).free;
}

TEST(HessianCheck, ConstructedSaddleIsFlaggedAndTheStretchedTubeIsAMinimum) {
  const StraightTube pulled = SolveStraight(0.4), pushed = SolveStraight(-0.8);
  const ArapEnergy E(pulled.mesh.V, pulled.mesh.F);
  // Both are first-order stationary.
  for (const StraightTube* t : {&pulled, &pushed}) {
    MatrixX3d g;
    E.Gradient(t->X, &g);
    EXPECT_LT(FreeGradientNorm(g, Free(*t)), 1e-8 * E.gradient_scale());
  }
  Result<HessianCheck> a = CheckHessian(E, pulled.X, Free(pulled));
  Result<HessianCheck> b = CheckHessian(E, pushed.X, Free(pushed));
  ASSERT_TRUE(a.ok() && b.ok()) << a.status().message() << b.status().message();
  EXPECT_TRUE(a->positive_definite);
  EXPECT_GT(a->smallest.front(), 0.0);
  EXPECT_FALSE(b->positive_definite);
  EXPECT_LT(b->smallest.front(), 0.0);
  EXPECT_LT(b->relative_smallest, -1e-6);
}

// The Lanczos path (shift-invert on CHOLMOD) gives the dense solver's smallest eigenvalues, for
// a PD and for an indefinite Hessian.
TEST(HessianCheck, LanczosAgreesWithTheDenseEigensolver) {
  for (double shift : {0.4, -0.8}) {
    const StraightTube t = SolveStraight(shift);
    const ArapEnergy E(t.mesh.V, t.mesh.F);
    HessianCheckOptions dense, lanczos;
    dense.dense_limit = 1 << 20;
    lanczos.dense_limit = 0;
    Result<HessianCheck> d = CheckHessian(E, t.X, Free(t), dense);
    Result<HessianCheck> l = CheckHessian(E, t.X, Free(t), lanczos);
    ASSERT_TRUE(d.ok() && l.ok()) << d.status().message() << l.status().message();
    ASSERT_EQ(d->smallest.size(), 3u);
    ASSERT_EQ(l->smallest.size(), 3u);
    const double scale = std::abs(d->smallest.back()) + std::abs(d->smallest.front());
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(l->smallest[k], d->smallest[k], 1e-7 * scale);
    EXPECT_EQ(l->positive_definite, d->positive_definite);
  }
}

TEST(HessianCheckBadInput, FreeVertexOutOfRangeOrRepeatedIsAnError) {
  const Mesh m = TubeMesh(6, 6, 1.0, 3.0);
  const ArapEnergy E(m.V, m.F);
  EXPECT_FALSE(CheckHessian(E, m.V, {0, 1, 100000}).ok());
  EXPECT_FALSE(CheckHessian(E, m.V, {3, 3}).ok());
  EXPECT_FALSE(CheckHessian(E, m.V, {}).ok());
  MatrixX3d bad = m.V;
  bad(0, 0) = std::nan("");
  EXPECT_FALSE(CheckHessian(E, bad, {1, 2}).ok());
}

}  // namespace
}  // namespace glass
