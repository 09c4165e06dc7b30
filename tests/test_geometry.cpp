#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

#include "shapes/primitives.h"
#include "solvers/geometry.h"
#include "test_util.h"

namespace glass {
namespace {

Mesh Square() { return test::UnitSquare(); }

double DirectedWeight(const MeshTopology& t, const EdgeWeightMatrix& W, int i, int j) {
  for (int e = 0; e < t.num_edges(); ++e) {
    if (t.edges(e, 0) == i && t.edges(e, 1) == j) return W(e, 0);
    if (t.edges(e, 0) == j && t.edges(e, 1) == i) return W(e, 1);
  }
  ADD_FAILURE() << "no edge " << i << "-" << j;
  return NAN;
}

TEST(Geometry, TopologyOfClosedSphereSatisfiesEuler) {
  const Mesh m = CubeSphereMesh(5);
  const MeshTopology t = BuildTopology(static_cast<int>(m.V.rows()), m.F);
  EXPECT_EQ(t.num_edges(), m.V.rows() + m.F.rows() - 2);
  for (int i = 0; i < t.num_vertices; ++i) {
    EXPECT_GE(t.degree(i), 3);
    for (int k = t.ring_offsets[i] + 1; k < t.ring_offsets[i + 1]; ++k)
      EXPECT_LT(t.ring[k - 1], t.ring[k]) << "ring of " << i << " not sorted";
    for (int k = t.ring_offsets[i]; k < t.ring_offsets[i + 1]; ++k) {
      const int e = t.ring_edge[k];
      EXPECT_TRUE((t.edges(e, 0) == i && t.edges(e, 1) == t.ring[k]) ||
                  (t.edges(e, 1) == i && t.edges(e, 0) == t.ring[k]));
    }
  }
  std::vector<int> comp;
  EXPECT_EQ(ConnectedComponents(t, &comp), 1);
}

TEST(Geometry, ComponentsOfTwoDisjointPieces) {
  Mesh a = GridMesh(2, 2);
  Mesh m;
  m.V.resize(2 * a.V.rows(), 3);
  m.V << a.V, a.V.rowwise() + Eigen::RowVector3d(5, 0, 0);
  m.F.resize(2 * a.F.rows(), 3);
  m.F << a.F, a.F.array() + static_cast<int>(a.V.rows());
  std::vector<int> comp;
  EXPECT_EQ(ConnectedComponents(BuildTopology(static_cast<int>(m.V.rows()), m.F), &comp), 2);
  EXPECT_NE(comp[0], comp[a.V.rows()]);
}

TEST(Geometry, CotangentWeightsOfSquare) {
  const Mesh m = Square();
  const MeshTopology t = BuildTopology(4, m.F);
  const EdgeWeightMatrix W = EdgeWeights(m.V, m.F, t, WeightType::kCotangentClamped);
  EXPECT_NEAR(DirectedWeight(t, W, 0, 2), 0.0, 1e-15);  // cot 90° = 0 on both sides
  EXPECT_NEAR(DirectedWeight(t, W, 0, 1), 0.5, 1e-15);  // ½ cot 45°, boundary edge
  EXPECT_NEAR(DirectedWeight(t, W, 1, 0), 0.5, 1e-15);
  EXPECT_NEAR(DirectedWeight(t, W, 2, 3), 0.5, 1e-15);
}

TEST(Geometry, ClampingRemovesNegativeCotangents) {
  // Obtuse triangle: the angle at vertex 2 is > 90°, so edge (0, 1) has a negative cotangent.
  Mesh m;
  m.V.resize(3, 3);
  m.V << 0, 0, 0, 2, 0, 0, 1, 0.2, 0;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  const MeshTopology t = BuildTopology(3, m.F);
  const Eigen::Vector3d a = (m.V.row(0) - m.V.row(2)).transpose(),
                        b = (m.V.row(1) - m.V.row(2)).transpose();
  const double cot = a.dot(b) / a.cross(b).norm();
  ASSERT_LT(cot, 0);
  EXPECT_NEAR(DirectedWeight(t, EdgeWeights(m.V, m.F, t, WeightType::kCotangent), 0, 1), 0.5 * cot,
              1e-15);
  EXPECT_EQ(DirectedWeight(t, EdgeWeights(m.V, m.F, t, WeightType::kCotangentClamped), 0, 1), 0.0);
  EXPECT_EQ(DirectedWeight(t, EdgeWeights(m.V, m.F, t, WeightType::kUniform), 0, 1), 1.0);
}

TEST(Geometry, MeanValueWeightsAreAsymmetric) {
  const Mesh m = Square();
  const MeshTopology t = BuildTopology(4, m.F);
  const EdgeWeightMatrix W = EdgeWeights(m.V, m.F, t, WeightType::kMeanValue);
  // From vertex 1 (right angle in triangle 0-1-2) to 0: tan(45°)/1 = 1.
  EXPECT_NEAR(DirectedWeight(t, W, 1, 0), 1.0, 1e-15);
  // From vertex 0 to 1: angle 45° at vertex 0, tan(22.5°)/1.
  EXPECT_NEAR(DirectedWeight(t, W, 0, 1), std::tan(M_PI / 8), 1e-15);
  // Diagonal from 0: two 45° corners, length √2.
  EXPECT_NEAR(DirectedWeight(t, W, 0, 2), 2 * std::tan(M_PI / 8) / std::sqrt(2.0), 1e-15);
}

TEST(Geometry, LaplacianIsSymmetricPsdWithZeroRowSums) {
  const Mesh m = CubeSphereMesh(4);
  const Eigen::SparseMatrix<double> L = CotangentLaplacian(m.V, m.F);
  const Eigen::MatrixXd D(L);
  EXPECT_LT((D - D.transpose()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(D.rowwise().sum().cwiseAbs().maxCoeff(), 1e-13);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(D);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-12);
  EXPECT_LT(std::abs(eig.eigenvalues()(0)), 1e-12);  // constants
  EXPECT_GT(eig.eigenvalues()(1), 1e-6);             // connected: one zero eigenvalue
}

TEST(Geometry, CotangentLaplacianHasLinearPrecisionOnFlatMeshes) {
  Mesh m = GridMesh(6, 5);
  m.V = test::Perturb(m.V, 0.02, 3);
  m.V.col(2).setZero();  // keep it planar, irregular in-plane
  const Eigen::SparseMatrix<double> L = CotangentLaplacian(m.V, m.F);
  const Eigen::VectorXd f = 2.0 * m.V.col(0) - 3.0 * m.V.col(1) + Eigen::VectorXd::Ones(m.V.rows());
  const Eigen::VectorXd Lf = L * f;
  for (int y = 1; y < 5; ++y)
    for (int x = 1; x < 6; ++x)
      EXPECT_NEAR(Lf(y * 7 + x), 0.0, 1e-12) << "interior vertex " << y * 7 + x;
}

TEST(Geometry, VertexAreasSumToSurfaceArea) {
  for (const Mesh& m : {CubeSphereMesh(6), TubeMesh(8, 10),
                        Mesh{test::Perturb(GridMesh(5, 5).V, 0.05, 1), GridMesh(5, 5).F}}) {
    double total = 0;
    for (Eigen::Index f = 0; f < m.F.rows(); ++f)
      total += 0.5 * (m.V.row(m.F(f, 1)) - m.V.row(m.F(f, 0)))
                         .cross(m.V.row(m.F(f, 2)) - m.V.row(m.F(f, 0)))
                         .norm();
    EXPECT_NEAR(VertexAreas(m.V, m.F, AreaType::kBarycentric).sum(), total, 1e-12 * total);
    EXPECT_NEAR(VertexAreas(m.V, m.F, AreaType::kVoronoi).sum(), total, 1e-12 * total);
  }
}

TEST(Geometry, VoronoiAreaOfRegularGridVertex) {
  // Interior vertex of a unit right-triangle grid: its Voronoi cell is the unit square around it.
  const Mesh m = GridMesh(4, 4, 4.0, 4.0);
  const Eigen::VectorXd A = VertexAreas(m.V, m.F, AreaType::kVoronoi);
  EXPECT_NEAR(A(2 * 5 + 2), 1.0, 1e-14);
}

TEST(Geometry, WeightTypeNames) {
  for (WeightType t : {WeightType::kCotangentClamped, WeightType::kCotangent, WeightType::kUniform,
                       WeightType::kMeanValue}) {
    Result<WeightType> r = WeightTypeFromName(WeightTypeName(t));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(*r, t);
  }
  Result<WeightType> bad = WeightTypeFromName("harmonic");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("harmonic"), std::string::npos);
}

}  // namespace
}  // namespace glass
