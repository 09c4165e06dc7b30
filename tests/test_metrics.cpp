// The paper's metrics against values computed by hand on tiny meshes, and the coverage search
// against brute force.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <random>

#include "eval/metrics.h"
#include "shapes/primitives.h"
#include "solvers/geometry.h"
#include "test_util.h"

namespace glass {
namespace {

// The unit square as two triangles: (0,0) (1,0) (1,1) (0,1), faces (0,1,2) and (0,2,3).
Mesh TwoTriangles() { return test::UnitSquare(); }

TEST(MeanVertexDistance, ByHand) {
  const Mesh m = TwoTriangles();
  MatrixX3d X = m.V;
  X(0, 0) += 3.0;  // one vertex moved by 3, another by 4 (0.8·5 in two axes: norm 5)
  X(2, 1) += 4.0;
  EXPECT_DOUBLE_EQ(MeanVertexDistance(X, m.V), (3.0 + 4.0) / 4.0);
}

TEST(MeshSmoothness, TwoTrianglesByHand) {
  // Cotangent weights: the diagonal's opposite angles are 90° (weight 0), each boundary edge has
  // one 45° opposite angle (weight ½ cot 45° = ½). Every vertex: ‖(LV)_i‖ = √½. Barycentric areas
  // 1/3 (vertices 0, 2: two triangles) and 1/6 (1, 3). ½ Σ ‖LV‖/A = ½ √½ (3 + 6 + 3 + 6) = 9/√2.
  const Mesh m = TwoTriangles();
  EXPECT_NEAR(MeshSmoothness(m.V, m.F), 9.0 / std::sqrt(2.0), 1e-12);
  // Area normalisation: Δ scales as 1/length, so the metric of a mesh twice as large is half.
  EXPECT_NEAR(MeshSmoothness(2.0 * m.V, m.F), 4.5 / std::sqrt(2.0), 1e-12);
  // The set average normalises each shape first: scale-free.
  EXPECT_NEAR(MeanMeshSmoothness({2.0 * m.V, 7.0 * m.V}, m.F),
              MeshSmoothness(m.V / std::sqrt(2.0), m.F), 1e-12);
}

TEST(MeanMeshSmoothness, AtUnitAreaTheUnitSquareScoresItsOwnValueAtEveryScale) {
  // The unit square has area 1, so at kArea every copy scores MeshSmoothness(V) = 9/√2 (above),
  // where kDiagonal shrinks it to diagonal 1 by √2, which multiplies the value by √2: 9.
  const Mesh m = TwoTriangles();
  EXPECT_NEAR(MeanMeshSmoothness({m.V, 2.0 * m.V, 7.0 * m.V}, m.F, SmoothnessScale::kArea),
              9.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(MeanMeshSmoothness({m.V}, m.F, SmoothnessScale::kDiagonal), 9.0, 1e-12);
}

TEST(MeanMeshSmoothness, AreaScaleIgnoresTheExtentThatTheDiagonalScaleCounts) {
  // A 2.5 × 1 sheet, curved: turning it 40° about z widens its bounding box (diagonal² from
  // a² + b² to a² + b² + 4ab cos θ sin θ, +30%), so the paper's kDiagonal value, which per pose is
  // kArea's times diagonal/√area, changes while the surface and its kArea value do not.
  const Mesh sheet = GridMesh(10, 4, 2.5, 1.0);
  MatrixX3d curved = sheet.V;
  curved.col(2) = 0.3 * (curved.col(0).array() - 1.25).square() + 0.1 * curved.col(1).array();
  const double c = std::cos(0.7), s = std::sin(0.7);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  const MatrixX3d turned = curved * R.transpose();
  auto at = [&](const MatrixX3d& P, SmoothnessScale scale) {
    return MeanMeshSmoothness({P}, sheet.F, scale);
  };
  const double area = at(curved, SmoothnessScale::kArea);
  EXPECT_NEAR(at(turned, SmoothnessScale::kArea), area, 1e-12 * area);
  EXPECT_NEAR(at(3.0 * turned, SmoothnessScale::kArea), area, 1e-12 * area);
  // The identity between the two, per pose.
  for (const MatrixX3d& P : {curved, turned}) {
    const double extent = PoseExtents({P}, sheet.F).mean;
    EXPECT_NEAR(at(P, SmoothnessScale::kDiagonal), extent * at(P, SmoothnessScale::kArea),
                1e-10 * area);
  }
  // The control: the turn changes the box, and with it the paper's value, by more than 10%.
  EXPECT_GT(at(turned, SmoothnessScale::kDiagonal) / at(curved, SmoothnessScale::kDiagonal), 1.1);
}

TEST(PoseExtents, ByHandOnSquaresAndARectangle) {
  // The unit square: diagonal √2, area 1; at any scale the same. A 2 × 1 rectangle: √5 / √2.
  const Mesh m = TwoTriangles();
  MatrixX3d rectangle = m.V;
  rectangle.col(0) *= 2.0;
  const ExtentSummary e = PoseExtents({m.V, 3.0 * m.V, rectangle}, m.F);
  const double square = std::sqrt(2.0), rect = std::sqrt(2.5);
  EXPECT_NEAR(e.min, square, 1e-12);
  EXPECT_NEAR(e.median, square, 1e-12);
  EXPECT_NEAR(e.mean, (2 * square + rect) / 3, 1e-12);
  EXPECT_NEAR(e.max, rect, 1e-12);
  EXPECT_EQ(PoseExtents({}, m.F).max, 0.0);
  // A collapsed pose (every vertex at one point) has no extent and is left out, not infinite.
  const MatrixX3d collapsed = MatrixX3d::Zero(m.V.rows(), 3);
  EXPECT_EQ(PoseExtents({collapsed}, m.F).max, 0.0);
  EXPECT_NEAR(PoseExtents({collapsed, rectangle}, m.F).min, rect, 1e-12);
}

TEST(MeshSmoothness, FlatInteriorOfAGridContributesNothing) {
  // A regular flat grid has ΔV = 0 at interior vertices: lifting one adds exactly its term.
  const Mesh g = GridMesh(4, 4);
  MatrixX3d lifted = g.V;
  lifted(12, 2) = 0.05;  // the centre vertex
  EXPECT_GT(MeshSmoothness(lifted, g.F), MeshSmoothness(g.V, g.F));
  MatrixX3d shifted = g.V;
  shifted.col(0).array() += 10.0;  // translation invariance
  EXPECT_NEAR(MeshSmoothness(shifted, g.F), MeshSmoothness(g.V, g.F), 1e-9);
}

TEST(MeshSmoothness, TetrahedronByHand) {
  // Regular tetrahedron with unit edges: all angles 60°, w_ij = ½(cot 60° + cot 60°) = 1/√3; each
  // vertex has 3 neighbours, (LV)_i = (1/√3) Σ_j (v_i − v_j) = (1/√3)·4(v_i − c) with c the
  // centroid, ‖v_i − c‖ = √(3/8); barycentric area = 3 faces · (√3/4)/3 = √3/4.
  MatrixX3d V(4, 3);
  V << 1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1;
  V /= std::sqrt(8.0);  // edge length 1
  MatrixX3i F(4, 3);
  F << 0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2;
  const double per_vertex = (4.0 / std::sqrt(3.0)) * std::sqrt(3.0 / 8.0) / (std::sqrt(3.0) / 4.0);
  EXPECT_NEAR(MeshSmoothness(V, F), 0.5 * 4 * per_vertex, 1e-12);
}

TEST(Novelty, CountsCopiesAndMeasuresTheRestToTheirNearestLandmark) {
  const Mesh m = CubeSphereMesh(3);
  const MatrixX3d A = m.V, B = test::Perturb(m.V, 0.2, 1), C = test::Perturb(m.V, 0.3, 2);
  const MatrixX3d near_a = test::Perturb(m.V, 0.01, 3), near_b = test::Perturb(B, 0.02, 4);
  const MatrixX3d mid = 0.5 * (A + C);
  Result<NoveltyResult> r = Novelty({A, B, C, near_a, near_b, mid}, {A, B, C});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->copies, 3);
  // Distances as Coverage measures them: after each shape's own normalisation.
  auto d = [](const MatrixX3d& x, const MatrixX3d& y) {
    const std::vector<MatrixX3d> n = NormalizeEach({x, y});
    return MeanVertexDistance(n[0], n[1]);
  };
  auto nearest = [&](const MatrixX3d& x) { return std::min({d(x, A), d(x, B), d(x, C)}); };
  std::vector<double> fresh = {nearest(near_a), nearest(near_b), nearest(mid)};
  std::sort(fresh.begin(), fresh.end());
  EXPECT_NEAR(r->median, fresh[1], 1e-12);
  EXPECT_NEAR(r->max, fresh[2], 1e-12);
  std::vector<double> spacing = {std::min(d(A, B), d(A, C)), std::min(d(B, A), d(B, C)),
                                 std::min(d(C, A), d(C, B))};
  std::sort(spacing.begin(), spacing.end());
  EXPECT_NEAR(r->spacing, spacing[1], 1e-12);
  // Only copies: no novelty at all.
  r = Novelty({A, B}, {A, B, C});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->copies, 2);
  EXPECT_EQ(r->median, 0.0);
  EXPECT_FALSE(Novelty({A}, {A}).ok());  // one landmark has no spacing
}

TEST(Coverage, ZeroWhenTheHoldoutIsInsideTheGeneratedSet) {
  const Mesh g = GridMesh(3, 3);
  MatrixX3d other = g.V;
  other(5, 0) += 0.1;
  // A scaled, shifted copy of a holdout shape is the same shape after normalisation.
  const MatrixX3d copy = (3.0 * g.V).rowwise() + Eigen::RowVector3d(1, 2, 3);
  Result<CoverageResult> c = Coverage({g.V, other}, {other, copy, g.V * 0.5 + other * 0.5});
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_NEAR(c->coverage, 0.0, 1e-15);
  EXPECT_EQ(c->nearest_index[0], 1);
  EXPECT_EQ(c->nearest_index[1], 0);
}

TEST(Coverage, ByHandOnAGrid) {
  // GridMesh(2, 2): 9 vertices, box diagonal √2. Moving the centre vertex within the plane
  // keeps the box, so after normalisation it moved 0.1/√2; the mean over 9 vertices is that / 9.
  const Mesh g = GridMesh(2, 2);
  MatrixX3d moved = g.V;
  moved(4, 0) += 0.1;
  MatrixX3d farther = g.V;
  farther(4, 1) += 0.3;
  Result<CoverageResult> c = Coverage({g.V}, {farther, moved});
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->coverage, 0.1 / std::sqrt(2.0) / 9.0, 1e-15);
  EXPECT_EQ(c->nearest_index[0], 1);
}

// `count` copies of a cube sphere, each under its own seeded noise (seeds first_seed, …).
std::vector<MatrixX3d> PerturbedSpheres(int count, unsigned first_seed) {
  const Mesh s = CubeSphereMesh(4);
  std::vector<MatrixX3d> out;
  for (int i = 0; i < count; ++i) out.push_back(test::Perturb(s.V, 0.05, first_seed + i));
  return out;
}

TEST(Coverage, ExactAgainstBruteForce) {
  const std::vector<MatrixX3d> holdout = PerturbedSpheres(12, 100),
                               generated = PerturbedSpheres(60, 200);
  Result<CoverageResult> c = Coverage(holdout, generated, 2);
  ASSERT_TRUE(c.ok());
  const std::vector<MatrixX3d> h = NormalizeEach(holdout), g = NormalizeEach(generated);
  double total = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    double best = INFINITY;
    for (const MatrixX3d& x : g) best = std::min(best, MeanVertexDistance(h[i], x));
    EXPECT_NEAR(c->nearest[i], best, 1e-14);
    total += best;
  }
  EXPECT_NEAR(c->coverage, total / h.size(), 1e-14);
}

// NearestDistances takes poses already normalised: the same distances as Coverage's, and a pose
// of the set itself at 0.
TEST(NearestDistances, EqualsCoveragesNearestOnNormalisedPoses) {
  const std::vector<MatrixX3d> queries = PerturbedSpheres(6, 300), set = PerturbedSpheres(40, 400);
  Result<CoverageResult> c = Coverage(queries, set, 1);
  ASSERT_TRUE(c.ok());
  const std::vector<MatrixX3d> q = NormalizeEach(queries), g = NormalizeEach(set);
  const std::vector<double> d = NearestDistances(q, g, 2);
  ASSERT_EQ(d.size(), queries.size());
  for (size_t i = 0; i < d.size(); ++i) EXPECT_EQ(d[i], c->nearest[i]) << i;
  EXPECT_EQ(NearestDistances({g[7]}, g)[0], 0.0);
  // Raw poses are not normalised by it: a scaled copy is far from its normalised original.
  EXPECT_GT(NearestDistances({MatrixX3d(3.0 * g[7])}, g)[0], 0.1);
}

// A quarter turn about z then a shift: the box's diagonal is kept, so normalisation commutes with
// it and the rigid alignment can undo it exactly.
MatrixX3d QuarterTurnAndShift(const MatrixX3d& X) {
  return (X * test::QuarterTurnZ().transpose()).rowwise() + Eigen::RowVector3d(0.3, -2, 5);
}

TEST(Coverage, RigidAlignmentUndoesARotationThatRawCoverageCounts) {
  const Mesh s = CubeSphereMesh(4);
  const MatrixX3d holdout = test::Perturb(s.V, 0.05, 1), other = test::Perturb(s.V, 0.05, 2);
  const MatrixX3d turned = QuarterTurnAndShift(holdout);
  Result<CoverageResult> raw = Coverage({holdout}, {other, turned});
  Result<CoverageResult> rigid = Coverage({holdout}, {other, turned}, 2, Alignment::kRigid);
  ASSERT_TRUE(raw.ok() && rigid.ok());
  EXPECT_GT(raw->coverage, 0.01);  // orientation counts as normalised
  EXPECT_NEAR(rigid->coverage, 0.0, 1e-13);
  EXPECT_EQ(rigid->nearest_index[0], 1);
  // Negative control: a mirror image is no rotation of an asymmetric shape.
  MatrixX3d mirrored = holdout;
  mirrored.col(0) *= -1.0;
  rigid = Coverage({holdout}, {mirrored}, 1, Alignment::kRigid);
  ASSERT_TRUE(rigid.ok());
  EXPECT_GT(rigid->coverage, 1e-3);
}

TEST(Coverage, RigidAlignmentExactAgainstBruteForceKabsch) {
  // Random rotations (which change the boxes' scales) of perturbed spheres; the reference aligns
  // each pair by its own Kabsch solve (Eigen's SVD with the reflection fix) on every vertex.
  const Mesh s = CubeSphereMesh(3);
  std::mt19937 rng(7);
  auto rotated = [&](const MatrixX3d& X) {
    return MatrixX3d(X * test::RandomRotation(rng).transpose());
  };
  std::vector<MatrixX3d> holdout, generated;
  for (int i = 0; i < 5; ++i) holdout.push_back(rotated(test::Perturb(s.V, 0.1, 100 + i)));
  for (int i = 0; i < 30; ++i) generated.push_back(rotated(test::Perturb(s.V, 0.1, 200 + i)));
  Result<CoverageResult> c = Coverage(holdout, generated, 2, Alignment::kRigid);
  ASSERT_TRUE(c.ok());
  const std::vector<MatrixX3d> h = NormalizeEach(holdout), g = NormalizeEach(generated);
  for (size_t i = 0; i < h.size(); ++i) {
    double best = INFINITY;
    for (const MatrixX3d& x : g) {
      const MatrixX3d a = h[i].rowwise() - h[i].colwise().mean();
      const MatrixX3d b = x.rowwise() - x.colwise().mean();
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(b.transpose() * a,
                                            Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
      const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();  // b → a
      best = std::min(best, MeanVertexDistance(a, b * R.transpose()));
    }
    EXPECT_NEAR(c->nearest[i], best, 1e-12);
    // Aligned, no pair is farther than as normalised here (small perturbations).
    Result<CoverageResult> raw = Coverage({holdout[i]}, generated);
    ASSERT_TRUE(raw.ok());
    EXPECT_LT(c->nearest[i], raw->nearest[0]);
  }
}

TEST(Novelty, RigidAlignmentCountsARotatedLandmarkAsACopy) {
  const Mesh m = CubeSphereMesh(3);
  const MatrixX3d A = test::Perturb(m.V, 0.2, 1), B = test::Perturb(m.V, 0.3, 2);
  const MatrixX3d turned = QuarterTurnAndShift(A);
  Result<NoveltyResult> raw = Novelty({turned}, {A, B});
  Result<NoveltyResult> rigid = Novelty({turned}, {A, B}, 1, Alignment::kRigid);
  ASSERT_TRUE(raw.ok() && rigid.ok());
  EXPECT_EQ(raw->copies, 0);
  EXPECT_EQ(rigid->copies, 1);
}

TEST(Coverage, RejectsEmptySetsAndMixedVertexCounts) {
  const Mesh g = GridMesh(2, 2);
  EXPECT_FALSE(Coverage({}, {g.V}).ok());
  EXPECT_FALSE(Coverage({g.V}, {}).ok());
  EXPECT_FALSE(Coverage({g.V}, {GridMesh(3, 3).V}).ok());
}

TEST(ResampleByArcLength, EquallySpacedFramesFromAnUnevenPath) {
  // A vertex moving along x as t³: uniform t is very uneven in distance, arc length is not.
  const Mesh g = GridMesh(1, 1);
  std::vector<MatrixX3d> dense;
  for (int k = 0; k <= 1000; ++k) {
    MatrixX3d X = g.V;
    X.col(0).array() += std::pow(k / 1000.0, 3);
    dense.push_back(X);
  }
  std::vector<MatrixX3d> uniform_t;
  for (int f = 0; f < 30; ++f) uniform_t.push_back(dense[f * 1000 / 29]);
  const std::vector<MatrixX3d> kept = ResampleByArcLength(dense, 30);
  ASSERT_EQ(kept.size(), 30u);
  EXPECT_EQ(kept.front(), dense.front());
  EXPECT_EQ(kept.back(), dense.back());
  const double step = 1.0 / 29;  // every vertex moves the same: mean distance = x distance
  EXPECT_LT(ConsecutiveDistanceStd(kept), 0.02 * step);
  EXPECT_GT(ConsecutiveDistanceStd(uniform_t), 0.5 * step);
}

TEST(ConsecutiveDistanceStd, ByHand) {
  // Distances 1 and 3: mean 2, population standard deviation 1.
  const Mesh g = GridMesh(1, 1);
  MatrixX3d a = g.V, b = g.V, c = g.V;
  b.col(1).array() += 1.0;
  c.col(1).array() += 4.0;
  EXPECT_NEAR(ConsecutiveDistanceStd({a, b, c}), 1.0, 1e-15);
  EXPECT_EQ(ConsecutiveDistanceStd({a}), 0.0);
}

}  // namespace
}  // namespace glass
