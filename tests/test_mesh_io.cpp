#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>

#include "io/mesh_io.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

namespace fs = std::filesystem;
using test::TempDir;
using test::WriteText;

// A non-manifold, non-watertight mesh: two triangles sharing only a vertex (bowtie), a fin of
// three triangles on one edge, and an unreferenced vertex. TriMesh would drop or duplicate here.
Mesh NonManifoldMesh() {
  Mesh m;
  m.V.resize(9, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0,  // triangle A
      -1, 0, 0, 0, -1, 0,            // triangle B shares vertex 0 only
      0.5, 0.5, 1, 0.5, 0.5, -1,     // two more faces on edge (1, 2): three faces on one edge
      0.3, 0.7, 0.2,                 // unused vertex
      2, 2, 2;                       // unused vertex
  m.F.resize(4, 3);
  m.F << 0, 1, 2, 0, 3, 4, 1, 2, 5, 2, 1, 6;
  return m;
}

std::string ErrorOf(const std::string& path, const ReadMeshOptions& o = {}) {
  Result<Mesh> r = ReadMesh(path, o);
  EXPECT_FALSE(r.ok()) << path << " should not load";
  return r.ok() ? "" : r.status().message();
}

void ExpectSame(const Mesh& a, const Mesh& b) {
  ASSERT_EQ(a.V.rows(), b.V.rows());
  ASSERT_EQ(a.F.rows(), b.F.rows());
  EXPECT_EQ(a.F, b.F);
  EXPECT_EQ(a.V, b.V);  // bit-exact: writers use round-trip formatting / IEEE doubles
}

TEST(MeshIo, RoundTripEveryFormatIsLossless) {
  const std::string dir = TempDir();
  const Mesh m{test::Perturb(CubeSphereMesh(4).V, 1e-3, 7), CubeSphereMesh(4).F};
  for (const std::string name : {"a.obj", "a.off", "a.ply"}) {
    ASSERT_TRUE(WriteMesh(dir + "/" + name, m).ok()) << name;
    Result<Mesh> r = ReadMesh(dir + "/" + name);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ExpectSame(m, *r);
  }
  WriteMeshOptions ascii;
  ascii.binary = false;
  ASSERT_TRUE(WriteMesh(dir + "/b.ply", m, ascii).ok());
  Result<Mesh> r = ReadMesh(dir + "/b.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ExpectSame(m, *r);
  // No temporaries left behind by the atomic writes.
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(MeshIo, NonManifoldMeshKeepsEveryVertexInOrder) {
  const std::string dir = TempDir();
  const Mesh m = NonManifoldMesh();
  for (const std::string name : {"n.obj", "n.off", "n.ply"}) {
    ASSERT_TRUE(WriteMesh(dir + "/" + name, m).ok());
    Result<Mesh> r = ReadMesh(dir + "/" + name);
    ASSERT_TRUE(r.ok()) << r.status().message();
    ExpectSame(m, *r);
  }
}

TEST(MeshIo, ObjFaceSyntaxVariants) {
  const std::string dir = TempDir();
  WriteText(dir + "/v.obj",
            "# comment\nmtllib x.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\n"
            "g part\nf 1/1/1 2/1/1 3/1/1\nf 1//1 -2//1 -1//1\n");
  Result<Mesh> r = ReadMesh(dir + "/v.obj");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->F.rows(), 2);
  EXPECT_EQ(r->F.row(1), Eigen::RowVector3i(0, 2, 3));
}

TEST(MeshIo, PolygonsAreErrorsUnlessTriangulationIsAsked) {
  const std::string dir = TempDir();
  WriteText(dir + "/q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const std::string msg = ErrorOf(dir + "/q.obj");
  EXPECT_NE(msg.find("q.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("non-triangle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("glass decimate --triangulate"), std::string::npos) << msg;  // a way out
  ReadMeshOptions o;
  o.triangulate = true;
  Result<Mesh> r = ReadMesh(dir + "/q.obj", o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->F.rows(), 2);
  EXPECT_EQ(r->F.row(0), Eigen::RowVector3i(0, 1, 2));
  EXPECT_EQ(r->F.row(1), Eigen::RowVector3i(0, 2, 3));
}

TEST(MeshIo, BigEndianBinaryPlyWithExtraProperties) {
  const std::string dir = TempDir();
  std::string s =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 1\nproperty list uchar int "
      "vertex_indices\n"
      "property float quality\nend_header\n";
  auto be32 = [&](uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  };
  auto bef = [&](float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    be32(u);
  };
  const float P[3][3] = {{0.5f, 0, 0}, {1, 2, 3}, {-1, 0.25f, 7}};
  for (auto& p : P) {
    for (float c : p) bef(c);
    s.push_back(static_cast<char>(200));
  }
  s.push_back(3);
  be32(0);
  be32(2);
  be32(1);
  bef(1.0f);
  WriteText(dir + "/be.ply", s);
  Result<Mesh> r = ReadMesh(dir + "/be.ply");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->V(2, 1), 0.25);
  EXPECT_EQ(r->V(1, 2), 3.0);
  EXPECT_EQ(r->F.row(0), Eigen::RowVector3i(0, 2, 1));
}

TEST(MeshIo, CgalOffMeshLoads) {
  const std::string path = test::CgalMesh("elephant.off");
  Result<Mesh> r = ReadMesh(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->V.rows(), 2775);
  EXPECT_EQ(r->F.rows(), 5558);
}

TEST(MeshIo, SharedHorseKeepsAllVerticesDespiteNonManifoldSpots) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent";
  Result<Mesh> r = ReadMesh(dir + "/horse-poses/1.obj");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->V.rows(), 8431);
  EXPECT_EQ(r->F.rows(), 16843);
  Result<Mesh> c = ReadMesh(dir + "/cactus/cactus0.ply");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->V.rows(), 5261);
  EXPECT_EQ(c->F.rows(), 10518);
}

// ----------------------------------------------------------------------------- bad inputs
TEST(MeshIoBadInput, UnreadableFile) {
  const std::string msg = ErrorOf(TempDir() + "/missing.obj");
  EXPECT_NE(msg.find("missing.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, EmptyFile) {
  const std::string p = TempDir() + "/empty.off";
  WriteText(p, "");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("empty.off"), std::string::npos);
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, ObjWithoutGeometry) {
  const std::string p = TempDir() + "/nothing.obj";
  WriteText(p, "# only a comment\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("no vertices"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, UnknownExtension) {
  const std::string p = TempDir() + "/mesh.stl";
  WriteText(p, "solid x\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("mesh.stl"), std::string::npos);
  EXPECT_NE(msg.find("unknown mesh extension"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, NanCoordinate) {
  const std::string p = TempDir() + "/nan.obj";
  WriteText(p, "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("nan.obj"), std::string::npos);
  EXPECT_NE(msg.find("vertex 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, InfCoordinate) {
  const std::string p = TempDir() + "/inf.off";
  WriteText(p, "OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("Inf"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, IndexOutOfRange) {
  const std::string p = TempDir() + "/range.obj";
  WriteText(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("range.obj:4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, PlyIndexOutOfRange) {
  const std::string p = TempDir() + "/range.ply";
  WriteText(p,
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
            "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, FaceWithTwoCorners) {
  const std::string p = TempDir() + "/two.off";
  WriteText(p, "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("2 corners"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, MalformedNumber) {
  const std::string p = TempDir() + "/bad.obj";
  WriteText(p, "v 0 0 0\nv 1 x 0\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("bad.obj:2"), std::string::npos) << msg;
}

TEST(MeshIoBadInput, TruncatedBinaryPly) {
  const std::string p = TempDir() + "/cut.ply";
  WriteText(p,
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n\x01\x02");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("cut.ply"), std::string::npos);
  // 3 records of 12 bytes cannot fit in the 2 left: refused before anything is reserved.
  EXPECT_NE(msg.find("claims 3 'vertex' records"), std::string::npos) << msg;
  // A body long enough for the claim but cut inside a record still says where it ends.
  WriteText(p,
            "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n"
            "property float y\nproperty float z\nelement face 2\nproperty list uchar int "
            "vertex_indices\nend_header\n" +
                std::string(12, '\0') + std::string(1, '\3') + std::string(3, '\0'));
  const std::string cut = ErrorOf(p);
  EXPECT_NE(cut.find("ends"), std::string::npos) << cut;
}

TEST(MeshIoBadInput, TruncatedOff) {
  const std::string p = TempDir() + "/cut.off";
  WriteText(p, "OFF\n4 2 0\n0 0 0\n1 0 0\n");
  const std::string msg = ErrorOf(p);
  EXPECT_NE(msg.find("claims 4 vertices and 2 faces"), std::string::npos) << msg;
  // Room for the claim, but the vertices stop early: where it ends is named.
  WriteText(p, "OFF\n3 0 0\n0 0 0\n1 0 0\n# a long comment that pads the file\n");
  const std::string cut = ErrorOf(p);
  EXPECT_NE(cut.find("2 of 3 vertices"), std::string::npos) << cut;
}

TEST(MeshIoBadInput, DegenerateFacesAreWarningsNotErrors) {
  const std::string p = TempDir() + "/deg.obj";
  WriteText(p, "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\nf 1 1 4\n");
  std::vector<std::string> warnings;
  Result<Mesh> r = ReadMesh(p, {}, &warnings);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("2 degenerate face"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("deg.obj"), std::string::npos);
}

TEST(MeshIoBadInput, WriteIntoMissingFolderFailsAndLeavesNothing) {
  const std::string dir = TempDir();
  const Status s = WriteMesh(dir + "/no/such/dir/out.obj", GridMesh(2, 2));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("out.obj"), std::string::npos) << s.message();
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(MeshIoBadInput, WriteRefusesNonFiniteMesh) {
  const std::string p = TempDir() + "/nan.obj";
  Mesh m = GridMesh(2, 2);
  m.V(3, 1) = std::nan("");
  EXPECT_FALSE(WriteMesh(p, m).ok());
  EXPECT_FALSE(fs::exists(p));
}

}  // namespace
}  // namespace glass
