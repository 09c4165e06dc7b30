// Mirror images (augment/symmetry.h): the closest point on a triangle, the symmetry map of a
// mirror-symmetric template found in any placement, the mirror image of a pose it was not built
// on, and the negative control, a lopsided blob with no mirror plane.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <random>

#include "augment/symmetry.h"
#include "eval/metrics.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

MatrixX3d Centred(const MatrixX3d& X) { return X.rowwise() - X.colwise().mean(); }

MatrixX3d Placed(const MatrixX3d& X, const Eigen::Matrix3d& Q, const Eigen::RowVector3d& t) {
  return (X * Q.transpose()).rowwise() + t;
}

TEST(ClosestPointOnTriangle, MatchesADenseSearchOverTheTriangle) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  auto random_point = [&]() { return Eigen::RowVector3d(g(rng), g(rng), g(rng)); };
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::RowVector3d a = random_point(), b = random_point(), c = random_point();
    const Eigen::RowVector3d p = 1.5 * random_point();
    const SurfacePoint q = ClosestPointOnTriangle(p, a, b, c);
    EXPECT_NEAR(q.barycentric.sum(), 1.0, 1e-12);
    EXPECT_GE(q.barycentric.minCoeff(), -1e-12);
    EXPECT_LT((q.barycentric(0) * a + q.barycentric(1) * b + q.barycentric(2) * c - q.point).norm(),
              1e-12);
    double best = std::numeric_limits<double>::infinity();
    constexpr int kSteps = 300;
    for (int i = 0; i <= kSteps; ++i)
      for (int j = 0; i + j <= kSteps; ++j) {
        const double u = double(i) / kSteps, v = double(j) / kSteps;
        best = std::min(best, (a + u * (b - a) + v * (c - a) - p).norm());
      }
    const double d = (q.point - p).norm();
    EXPECT_LE(d, best + 1e-12) << trial;  // never farther than any sampled point
    // and within the sampling's resolution of the best one
    EXPECT_GT(d, best - 2.0 * ((b - a).norm() + (c - a).norm()) / kSteps) << trial;
  }
}

TEST(MirrorMap, FindsTheMirrorPlaneOfAPlacedEggAndMirrorsItsBentPose) {
  // EggMesh(8): the cube-sphere's vertex set is symmetric under y → −y, its diagonals are not.
  const Mesh egg = EggMesh(8);
  std::mt19937 rng(3);
  const Eigen::Matrix3d Q = test::RandomRotation(rng);
  const Eigen::RowVector3d t(0.4, -1.2, 2.5);
  // The bent pose first: the map must pick the straight egg as its reference.
  const std::vector<MatrixX3d> poses = {Placed(EggMesh(8, 0.5).V, Q, t), Placed(egg.V, Q, t)};
  Result<MirrorMap> map = FindMirrorMap(poses, egg.F);
  ASSERT_TRUE(map.ok()) << map.status().message();
  EXPECT_EQ(map->reference, 1);
  EXPECT_NEAR(map->reflection.determinant(), -1.0, 1e-12);
  EXPECT_LT((map->reflection.transpose() * map->reflection - Eigen::Matrix3d::Identity()).norm(),
            1e-12);
  // The plane is the egg's y = 0, placed: S = Q diag(1, −1, 1) Qᵀ.
  const Eigen::Matrix3d expected = Q * Eigen::Vector3d(1, -1, 1).asDiagonal() * Q.transpose();
  EXPECT_LT((map->reflection - expected).norm(), 1e-9);
  EXPECT_LT(map->edge_change, 1e-9);
  EXPECT_LT(map->fit_residual, 1e-9);
  const double scale = BoundingBoxDiagonal(poses[1]);
  // The straight egg is its own mirror image, and mirroring twice gives the pose back.
  const MatrixX3d M = Mirror(poses[1], egg.F, *map);
  EXPECT_LT((M - poses[1]).cwiseAbs().maxCoeff(), 1e-9 * scale);
  const MatrixX3d back = Mirror(Mirror(poses[0], egg.F, *map), egg.F, *map);
  EXPECT_LT((back - poses[0]).cwiseAbs().maxCoeff(), 1e-9 * scale);
  // The pose bent by +b mirrors to the one bent by −b (up to where the plane passes: through
  // each pose's own centroid).
  const MatrixX3d mirrored = Mirror(poses[0], egg.F, *map);
  const MatrixX3d other = Placed(EggMesh(8, -0.5).V, Q, t);
  EXPECT_LT((Centred(mirrored) - Centred(other)).cwiseAbs().maxCoeff(), 1e-9 * scale);
  // ... which is not the pose itself.
  EXPECT_GT((Centred(mirrored) - Centred(poses[0])).cwiseAbs().maxCoeff(), 0.05 * scale);
}

// EggMesh on a triangulation without the mirror symmetry (turned 20°, tapered: no central
// symmetry either). Its mirror images are no longer vertex permutations, so σ(i) lies inside
// faces and Mirror samples the bent pose's piecewise-linear surface: exact up to that surface's
// departure from the smooth one (bench/sweep_mirror --egg: 1.1e-3 of the diagonal at b = 0.8,
// smoothness within 0.3% of the true mirror image's).
TEST(MirrorMap, MirrorsABentEggOnAnAsymmetricTriangulationToItsTrueMirrorImage) {
  const Mesh egg = EggMesh(16, 0.0, 20.0, 0.25);
  const std::vector<MatrixX3d> poses = {egg.V, EggMesh(16, 0.8, 20.0, 0.25).V};
  Result<MirrorMap> map = FindMirrorMap(poses, egg.F);
  ASSERT_TRUE(map.ok()) << map.status().message();
  EXPECT_EQ(map->reference, 0);
  const Eigen::Matrix3d y_plane = Eigen::Vector3d(1, -1, 1).asDiagonal();
  // ICP matches vertices, not surfaces: on vertices that are not symmetric the plane tilts a
  // little (measured 0.012, 0.7°), and the ARAP fit and the face frames absorb it.
  EXPECT_LT((map->reflection - y_plane).norm(), 0.03);
  const MatrixX3d truth = EggMesh(16, -0.8, 20.0, 0.25).V;
  const MatrixX3d M = Mirror(poses[1], egg.F, *map);
  const double diag = BoundingBoxDiagonal(truth);
  const double error = (Centred(M) - Centred(truth)).rowwise().norm().mean() / diag;
  EXPECT_LT(error, 3e-3);
  // The pose itself is 20 times farther from the truth: the check can tell a mirror image.
  EXPECT_GT((Centred(poses[1]) - Centred(truth)).rowwise().norm().mean() / diag, 20 * error);
  // As smooth as the true mirror image (the paper's metric at unit diagonal).
  EXPECT_NEAR(MeanMeshSmoothness({M}, egg.F) / MeanMeshSmoothness({truth}, egg.F), 1.0, 0.01);
}

TEST(MirrorMap, ALopsidedBlobIsNotItsOwnMirrorImage) {
  // The negative control of the egg's: a sphere with five random bumps has no mirror plane, so
  // the best reflection leaves a residual and the blob's mirror image is another shape. (The map
  // itself stays close to an isometry: the ARAP fit bends onto the reflected blob, so
  // edge_change cannot tell the two apart, and glass leaves symmetry to the user.)
  const Mesh sphere = CubeSphereMesh(8);
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::vector<Eigen::RowVector3d> centres;
  for (int k = 0; k < 5; ++k)
    centres.push_back(Eigen::RowVector3d(g(rng), g(rng), g(rng)).normalized());
  MatrixX3d blob = sphere.V;
  for (Eigen::Index i = 0; i < blob.rows(); ++i) {
    double r = 1.0;
    for (int k = 0; k < 5; ++k)
      r += (0.3 + 0.15 * k) * std::exp(-(sphere.V.row(i) - centres[k]).squaredNorm() / 0.2);
    blob.row(i) *= r;
  }
  Result<MirrorMap> map = FindMirrorMap({blob}, sphere.F);
  ASSERT_TRUE(map.ok()) << map.status().message();
  EXPECT_GT(map->reflection_residual, 0.01);
  const MatrixX3d M = Mirror(blob, sphere.F, *map);
  EXPECT_GT((M - blob).rowwise().norm().mean(), 0.01 * BoundingBoxDiagonal(blob));
  // The fit moved here, and the mirror image keeps the blob's triangles: none folds or collapses
  // (snapping the partners onto the surface did: several vertices on one edge).
  auto area = [&](const MatrixX3d& X, int f) {
    return (X.row(sphere.F(f, 1)) - X.row(sphere.F(f, 0)))
        .cross(X.row(sphere.F(f, 2)) - X.row(sphere.F(f, 0)))
        .norm();
  };
  double smallest = std::numeric_limits<double>::infinity();
  for (int f = 0; f < sphere.F.rows(); ++f)
    smallest = std::min(smallest, area(M, f) / area(blob, f));
  EXPECT_GT(smallest, 0.2);
}

TEST(MirrorMap, RejectsAnEmptyPoseListAndATooSmallMesh) {
  const Mesh sphere = CubeSphereMesh(2);
  Result<MirrorMap> none = FindMirrorMap({}, sphere.F);
  EXPECT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no poses"), std::string::npos);
  MatrixX3i F(1, 3);
  F << 0, 1, 2;
  Result<MirrorMap> tiny = FindMirrorMap({MatrixX3d::Identity(3, 3)}, F);
  EXPECT_FALSE(tiny.ok());
  EXPECT_NE(tiny.status().message().find("at least 4 vertices"), std::string::npos);
}

}  // namespace
}  // namespace glass
