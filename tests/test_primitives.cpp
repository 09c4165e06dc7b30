#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "shapes/primitives.h"
#include "solvers/geometry.h"

namespace glass {
namespace {

// Signed volume of a closed, outward-oriented mesh (positive).
double Volume(const Mesh& m) {
  double v = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    v += m.V.row(m.F(f, 0)).dot(m.V.row(m.F(f, 1)).cross(m.V.row(m.F(f, 2)))) / 6.0;
  return v;
}

TEST(Primitives, CubeSphereCountsOrientationAndRadius) {
  for (int n : {2, 5, 16}) {
    const Mesh m = CubeSphereMesh(n, 2.0);
    EXPECT_EQ(m.V.rows(), 6 * n * n + 2);
    EXPECT_EQ(m.F.rows(), 12 * n * n);
    EXPECT_LT((m.V.rowwise().norm().array() - 2.0).abs().maxCoeff(), 1e-14);
    EXPECT_GT(Volume(m), 0.7 * 4.0 / 3.0 * M_PI * 8.0);  // outward and close to the ball
    const MeshTopology t = BuildTopology(static_cast<int>(m.V.rows()), m.F);
    EXPECT_EQ(t.num_edges(), m.V.rows() + m.F.rows() - 2);  // closed genus 0
  }
}

// The distance from each row of P to the nearest row of V, at its largest over P.
double FarthestFromVertices(const MatrixX3d& P, const MatrixX3d& V) {
  double farthest = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    farthest = std::max(farthest, (V.rowwise() - P.row(i)).rowwise().norm().minCoeff());
  return farthest;
}

// On the untilted cube-sphere the vertex set is symmetric under y → −y, so the egg bent by b,
// reflected, is the egg bent by −b with its vertices permuted: for every vertex of one, the other
// has a vertex at its reflection (to rounding). The tapered egg keeps the plane; the volume
// stays positive (outward) and the bend keeps it (near-isometric).
TEST(Primitives, EggBentByMinusBIsTheMirrorImageOfTheEggBentByB) {
  const Eigen::Matrix3d y_mirror = Eigen::Vector3d(1, -1, 1).asDiagonal();
  for (double taper : {0.0, 0.25}) {
    const Mesh a = EggMesh(6, 0.7, 0.0, taper), b = EggMesh(6, -0.7, 0.0, taper);
    EXPECT_EQ(a.V.rows(), CubeSphereMesh(6).V.rows());
    const MatrixX3d reflected = a.V * y_mirror;
    EXPECT_LT(FarthestFromVertices(reflected, b.V), 1e-12);
    // and the bend is not a symmetry: the egg bent by b is not its own mirror image
    EXPECT_GT(FarthestFromVertices(reflected, a.V), 0.1);
    const double straight = Volume(EggMesh(6, 0.0, 0.0, taper));
    EXPECT_GT(straight, 0.0);
    EXPECT_NEAR(Volume(a) / straight, 1.0, 0.02);
  }
  // Turned 20° about x, the triangulation loses the symmetry: some reflected vertex is far from
  // every vertex (the surface keeps it).
  const Mesh t = EggMesh(6, 0.0, 20.0, 0.25);
  EXPECT_GT(FarthestFromVertices(t.V * y_mirror, t.V), 0.05);
}

TEST(Primitives, BentTubeMatchesTheIssueSpecification) {
  const DeformationProblem p = BentTubeProblem();
  ASSERT_EQ(p.mesh.V.rows(), 110 * 64);
  EXPECT_NEAR(p.mesh.V(64 * 109, 2), 10.0, 1e-14);
  EXPECT_NEAR(p.mesh.V(64 * 5 + 3, 2), 50.0 / 109.0, 1e-14);
  const double angle = std::atan2(p.mesh.V(64 * 5 + 3, 1), p.mesh.V(64 * 5 + 3, 0));
  EXPECT_NEAR(angle, 2 * M_PI * 3.5 / 64, 1e-14);
  ASSERT_EQ(p.fixed.size(), 128u);
  // Last ring: rotated 60° about +y through (0, 0, 5): its centre moves to (5 sin 60°, 0, 5 + 5 cos
  // 60°).
  Eigen::RowVector3d centre = p.targets.bottomRows(64).colwise().mean();
  EXPECT_NEAR(centre(0), 5 * std::sin(M_PI / 3), 1e-12);
  EXPECT_NEAR(centre(2), 5 + 5 * std::cos(M_PI / 3), 1e-12);
  // Outward orientation: face normals point away from the axis.
  for (Eigen::Index f = 0; f < p.mesh.F.rows(); f += 97) {
    const Eigen::RowVector3d a = p.mesh.V.row(p.mesh.F(f, 0)), b = p.mesh.V.row(p.mesh.F(f, 1)),
                             c = p.mesh.V.row(p.mesh.F(f, 2));
    Eigen::RowVector3d centroid = (a + b + c) / 3.0;
    centroid(2) = 0;
    EXPECT_GT((b - a).cross(c - a).dot(centroid), 0) << "face " << f;
  }
}

TEST(Primitives, SphereCapProblemSizes) {
  const DeformationProblem p = SphereCapProblem(16);
  EXPECT_EQ(p.mesh.V.rows(), 1538);
  EXPECT_GT(p.fixed.size(), 100u);
  EXPECT_EQ(p.targets.rows(), static_cast<Eigen::Index>(p.fixed.size()));
}

TEST(Primitives, GridIsPlanarAndCounterClockwise) {
  const Mesh m = GridMesh(3, 2, 3.0, 2.0);
  EXPECT_EQ(m.V.rows(), 12);
  EXPECT_EQ(m.F.rows(), 12);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::RowVector3d a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    EXPECT_NEAR((b - a).cross(c - a)(2), 1.0, 1e-14);
  }
}

}  // namespace
}  // namespace glass
