#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "io/dataset.h"
#include "io/mesh_io.h"
#include "resolution/decimate.h"
#include "shapes/primitives.h"
#include "solvers/geometry.h"
#include "test_util.h"

namespace glass {
namespace {

void ExpectValidSubset(const Mesh& high, const Decimation& d, int target) {
  ASSERT_EQ(d.low.V.rows(), target);
  ASSERT_EQ(static_cast<int>(d.to_original.size()), target);
  std::set<int> seen;
  for (int k = 0; k < target; ++k) {
    const int o = d.to_original[k];
    ASSERT_GE(o, 0);
    ASSERT_LT(o, high.V.rows());
    EXPECT_TRUE(seen.insert(o).second) << "original vertex " << o << " used twice";
    EXPECT_EQ(d.low.V.row(k), high.V.row(o)) << "low-res vertex " << k << " moved";
    if (k > 0) {
      EXPECT_LT(d.to_original[k - 1], o);  // keeps the input's order
    }
  }
  // A manifold triangulation: every edge in one or two faces, every vertex used.
  const MeshTopology t = BuildTopology(target, d.low.F);
  std::map<std::pair<int, int>, int> faces_per_edge;
  for (Eigen::Index f = 0; f < d.low.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = d.low.F(f, c), b = d.low.F(f, (c + 1) % 3);
      ++faces_per_edge[{std::min(a, b), std::max(a, b)}];
    }
  for (const auto& [e, n] : faces_per_edge) EXPECT_LE(n, 2);
  for (int i = 0; i < target; ++i) EXPECT_GT(t.degree(i), 0);
}

TEST(Decimate, SphereKeepsAVertexSubsetAndStaysClosed) {
  const Mesh m = CubeSphereMesh(12);  // 866 vertices
  DecimationOptions o;
  o.target_vertices = 200;
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectValidSubset(m, *d, 200);
  // Closed genus 0 stays closed genus 0: E = V + F − 2.
  EXPECT_EQ(BuildTopology(200, d->low.F).num_edges(), 200 + d->low.F.rows() - 2);
}

// An unreferenced vertex (in no face, here inserted in the middle of the vertex list) is kept, in
// no face, at its place in the order; every other vertex of the result is in a face.
TEST(Decimate, AVertexInNoFaceIsKeptAndStaysInNoFace) {
  const Mesh sphere = CubeSphereMesh(12);
  const int n = static_cast<int>(sphere.V.rows()), extra = 100;
  Mesh m{MatrixX3d(n + 1, 3), sphere.F};
  m.V.topRows(extra) = sphere.V.topRows(extra);
  m.V.row(extra) << 0.1, 0.2, 0.3;
  m.V.bottomRows(n - extra) = sphere.V.bottomRows(n - extra);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (m.F(f, c) >= extra) ++m.F(f, c);
  DecimationOptions o;
  o.target_vertices = 200;
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ASSERT_EQ(d->low.V.rows(), 200);
  const auto it = std::find(d->to_original.begin(), d->to_original.end(), extra);
  ASSERT_NE(it, d->to_original.end()) << "the vertex in no face was dropped";
  const int k = static_cast<int>(it - d->to_original.begin());
  const MeshTopology t = BuildTopology(200, d->low.F);
  EXPECT_EQ(t.degree(k), 0);
  for (int i = 0; i < 200; ++i)
    if (i != k) EXPECT_GT(t.degree(i), 0) << "low-res vertex " << i;
  EXPECT_TRUE(std::is_sorted(d->to_original.begin(), d->to_original.end()));
}

TEST(Decimate, EveryPoseOfADatasetIsDecimatedConsistently) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent";
  Result<Dataset> ds = LoadDataset(dir + "/horse-poses");
  ASSERT_TRUE(ds.ok()) << ds.status().message();
  DecimationOptions o;
  Result<Decimation> d = DecimateKeepingVertices(ds->mesh(0), o);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectValidSubset(ds->mesh(0), *d, 1000);
  for (int k = 0; k < ds->num_poses(); ++k) {
    const MatrixX3d low = RestrictToSubset(ds->poses[k], d->to_original);
    for (int i = 0; i < 1000; i += 37) EXPECT_EQ(low.row(i), ds->poses[k].row(d->to_original[i]));
  }
}

TEST(Decimate, CgalMeshDecimates) {
  Result<Mesh> m = ReadMesh(test::CgalMesh("elephant.off"));
  ASSERT_TRUE(m.ok());
  DecimationOptions o;
  o.target_vertices = 500;
  Result<Decimation> d = DecimateKeepingVertices(*m, o);
  ASSERT_TRUE(d.ok()) << d.status().message();
  ExpectValidSubset(*m, *d, 500);
}

TEST(Decimate, MapFileRoundTrip) {
  const std::string p = test::TempDir() + "/map.txt";
  const std::vector<int> map = {3, 7, 8, 100};
  ASSERT_TRUE(WriteIndexMap(p, map).ok());
  Result<std::vector<int>> r = ReadIndexMap(p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, map);
}

TEST(DecimateBadInput, NonManifoldMeshIsRejected) {
  // Three triangles on one edge: OpenMesh cannot hold it.
  Mesh m;
  m.V.resize(5, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  m.F.resize(3, 3);
  m.F << 0, 1, 2, 1, 0, 3, 0, 1, 4;
  DecimationOptions o;
  o.target_vertices = 4;
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("not a manifold"), std::string::npos) << d.status().message();
}

TEST(DecimateBadInput, DegenerateFaceIsRejectedNotAsserted) {
  // OpenMesh's add_face asserts on a face repeating a vertex; the check before it names the face.
  Mesh m = CubeSphereMesh(4);
  m.F.row(7) << m.F(7, 0), m.F(7, 0), m.F(7, 1);
  DecimationOptions o;
  o.target_vertices = 50;
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("face 7 repeats a vertex"), std::string::npos)
      << d.status().message();
}

TEST(DecimateBadInput, FaceIndexOutOfRangeAndNonFinitePositions) {
  DecimationOptions o;
  o.target_vertices = 50;
  Mesh m = CubeSphereMesh(4);
  m.F(3, 2) = static_cast<int>(m.V.rows());
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("face index is out of range"), std::string::npos)
      << d.status().message();
  m = CubeSphereMesh(4);
  m.V(5, 0) = INFINITY;
  d = DecimateKeepingVertices(m, o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("NaN or Inf"), std::string::npos) << d.status().message();
}

TEST(DecimateBadInput, TargetNotBelowVertexCount) {
  const Mesh m = CubeSphereMesh(3);
  DecimationOptions o;
  o.target_vertices = 1000;
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("not below"), std::string::npos);
}

TEST(DecimateBadInput, UnreachableTarget) {
  // A rough sphere where the normal-flip guard forbids almost every collapse.
  const Mesh sphere = CubeSphereMesh(6);
  const Mesh m{test::Perturb(sphere.V, 0.05, 3), sphere.F};
  DecimationOptions o;
  o.target_vertices = 10;
  o.max_normal_deviation_deg = 1.0;
  Result<Decimation> d = DecimateKeepingVertices(m, o);
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("unreachable"), std::string::npos) << d.status().message();
}

TEST(DecimateBadInput, MapListingAVertexTwice) {
  const std::string p = test::TempDir() + "/map.txt";
  test::WriteText(p, "1\n2\n1\n");
  Result<std::vector<int>> r = ReadIndexMap(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("twice"), std::string::npos);
}

}  // namespace
}  // namespace glass
