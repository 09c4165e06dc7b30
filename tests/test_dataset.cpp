#include <gtest/gtest.h>

#include <filesystem>

#include "io/dataset.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

using test::TempDir;
using test::WriteText;

// A folder with poses 1, 2, 10 of a small grid (written out of natural order on purpose).
std::string PoseFolder(const Mesh& m) {
  const std::string dir = TempDir();
  for (int k : {10, 1, 2}) {
    const Mesh pose{test::Perturb(m.V, 0.01, k), m.F};
    EXPECT_TRUE(WriteMesh(dir + "/" + std::to_string(k) + ".obj", pose).ok());
  }
  return dir;
}

std::string ErrorOf(const std::string& path, const DatasetOptions& o = {}) {
  Result<Dataset> r = LoadDataset(path, o);
  EXPECT_FALSE(r.ok());
  return r.ok() ? "" : r.status().message();
}

TEST(Dataset, LoadsFolderInNaturalOrder) {
  const Mesh m = GridMesh(4, 3);
  const std::string dir = PoseFolder(m);
  Result<Dataset> ds = LoadDataset(dir);
  ASSERT_TRUE(ds.ok()) << ds.status().message();
  ASSERT_EQ(ds->num_poses(), 3);
  EXPECT_EQ(ds->num_vertices(), 20);
  EXPECT_NE(ds->files[0].find("/1.obj"), std::string::npos);
  EXPECT_NE(ds->files[1].find("/2.obj"), std::string::npos);
  EXPECT_NE(ds->files[2].find("/10.obj"), std::string::npos);
  EXPECT_EQ(ds->F, m.F);
  EXPECT_EQ(ds->poses[2], test::Perturb(m.V, 0.01, 10));
  EXPECT_TRUE(ds->warnings.empty());
}

TEST(Dataset, NaturalOrder) {
  EXPECT_TRUE(NaturalLess("2.obj", "10.obj"));
  EXPECT_FALSE(NaturalLess("10.obj", "2.obj"));
  EXPECT_TRUE(NaturalLess("cactus9.ply", "cactus10.ply"));
  EXPECT_TRUE(NaturalLess("0001.obj", "0002.obj"));
  EXPECT_TRUE(NaturalLess("a", "b"));
  EXPECT_FALSE(NaturalLess("a", "a"));
}

TEST(Dataset, ListFileResolvesRelativePaths) {
  const Mesh m = GridMesh(2, 2);
  const std::string dir = PoseFolder(m);
  WriteText(dir + "/list.txt", "# poses\n10.obj\n  2.obj  \n\n");
  Result<Dataset> ds = LoadDataset(dir + "/list.txt");
  ASSERT_TRUE(ds.ok()) << ds.status().message();
  ASSERT_EQ(ds->num_poses(), 2);
  EXPECT_EQ(ds->poses[0], test::Perturb(m.V, 0.01, 10));
}

TEST(Dataset, NonMeshFilesAreReportedNotSilentlySkipped) {
  const std::string dir = PoseFolder(GridMesh(2, 2));
  WriteText(dir + "/mask.txt", "1 2 3\n");
  Result<Dataset> ds = LoadDataset(dir);
  ASSERT_TRUE(ds.ok());
  ASSERT_EQ(ds->warnings.size(), 1u);
  EXPECT_NE(ds->warnings[0].find("mask.txt"), std::string::npos) << ds->warnings[0];
  DatasetOptions strict;
  strict.strict_extensions = true;
  const std::string msg = ErrorOf(dir, strict);
  EXPECT_NE(msg.find("mask.txt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown mesh extension"), std::string::npos) << msg;
}

TEST(Dataset, SharedCactusLoads) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent";
  Result<Dataset> ds = LoadDataset(dir + "/cactus");
  ASSERT_TRUE(ds.ok()) << ds.status().message();
  EXPECT_EQ(ds->num_poses(), 19);
  EXPECT_EQ(ds->num_vertices(), 5261);
  EXPECT_NE(ds->files[0].find("cactus0.ply"), std::string::npos);
  EXPECT_NE(ds->files[18].find("cactus18.ply"), std::string::npos);
  // cactusBottomMask.txt is listed, not dropped silently.
  bool mentioned = false;
  for (const auto& w : ds->warnings)
    mentioned |= w.find("cactusBottomMask.txt") != std::string::npos;
  EXPECT_TRUE(mentioned);
}

// ------------------------------------------------------------------------------ bad inputs
TEST(DatasetBadInput, VertexCountDiffers) {
  const std::string dir = PoseFolder(GridMesh(2, 2));
  ASSERT_TRUE(WriteMesh(dir + "/3.obj", GridMesh(3, 2)).ok());
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("3.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("vertex count differs"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1.obj"), std::string::npos) << msg;
}

TEST(DatasetBadInput, FaceCountDiffers) {
  const Mesh m = GridMesh(2, 2);
  const std::string dir = PoseFolder(m);
  Mesh fewer{m.V, m.F.topRows(m.F.rows() - 1)};
  ASSERT_TRUE(WriteMesh(dir + "/3.obj", fewer).ok());
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("face count differs"), std::string::npos) << msg;
}

TEST(DatasetBadInput, FaceListDiffers) {
  const Mesh m = GridMesh(2, 2);
  const std::string dir = PoseFolder(m);
  Mesh other = m;
  std::swap(other.F(3, 0), other.F(3, 1));
  ASSERT_TRUE(WriteMesh(dir + "/3.obj", other).ok());
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("3.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("face list differs"), std::string::npos) << msg;
  EXPECT_NE(msg.find("face 3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("the same corners in the opposite order: a flipped face"), std::string::npos)
      << msg;
  // Another triangle altogether.
  other = m;
  other.F(3, 0) = (m.F(3, 0) + 1) % static_cast<int>(m.V.rows());
  ASSERT_TRUE(WriteMesh(dir + "/3.obj", other).ok());
  const std::string msg2 = ErrorOf(dir);
  EXPECT_NE(msg2.find("face list differs"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find("not the same triangulation"), std::string::npos) << msg2;
}

// Exporters may start a face at another corner: (b, c, a) is the triangle (a, b, c), with its
// orientation, so the poses are one mesh, and the first file's face list is the dataset's.
TEST(Dataset, FacesStartingAtAnotherCornerAreTheSameTriangulation) {
  const Mesh m = GridMesh(2, 2);
  const std::string dir = PoseFolder(m);
  Mesh rotated = m;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    rotated.F.row(f) << m.F(f, (f + 1) % 3), m.F(f, (f + 2) % 3), m.F(f, f % 3);
  ASSERT_TRUE(WriteMesh(dir + "/3.obj", rotated).ok());
  Result<Dataset> d = LoadDataset(dir);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->num_poses(), 4);  // 1, 2, 3, 10
  EXPECT_EQ(d->F, m.F);
}

TEST(DatasetBadInput, NanInOnePose) {
  const std::string dir = PoseFolder(GridMesh(2, 2));
  WriteText(dir + "/5.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("5.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("NaN"), std::string::npos) << msg;
}

TEST(DatasetBadInput, NonTriangleFace) {
  const std::string dir = TempDir();
  WriteText(dir + "/q.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("non-triangle"), std::string::npos) << msg;
  DatasetOptions o;
  o.triangulate = true;
  EXPECT_TRUE(LoadDataset(dir, o).ok());
}

TEST(DatasetBadInput, UnreadableListedFile) {
  const std::string dir = TempDir();
  WriteText(dir + "/list.txt", "gone.obj\n");
  const std::string msg = ErrorOf(dir + "/list.txt");
  EXPECT_NE(msg.find("gone.obj"), std::string::npos) << msg;
}

TEST(DatasetBadInput, UnknownExtensionInList) {
  const std::string dir = TempDir();
  WriteText(dir + "/x.stl", "solid\n");
  WriteText(dir + "/list.txt", "x.stl\n");
  const std::string msg = ErrorOf(dir + "/list.txt");
  EXPECT_NE(msg.find("x.stl"), std::string::npos) << msg;
}

TEST(DatasetBadInput, EmptyFolder) {
  const std::string dir = TempDir();
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("no mesh files"), std::string::npos) << msg;
}

TEST(DatasetBadInput, MissingPath) {
  const std::string msg = ErrorOf(TempDir() + "/nope");
  EXPECT_NE(msg.find("does not exist"), std::string::npos) << msg;
}

TEST(DatasetBadInput, EmptyMeshFile) {
  const std::string dir = PoseFolder(GridMesh(2, 2));
  WriteText(dir + "/0.ply", "");
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("0.ply"), std::string::npos) << msg;
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
}

TEST(DatasetBadInput, ADanglingLinkInTheFolderIsNamedNotSkipped) {
  const std::string dir = PoseFolder(GridMesh(2, 2));
  std::filesystem::create_symlink(dir + "/gone.obj", dir + "/5.obj");
  const std::string msg = ErrorOf(dir);
  EXPECT_NE(msg.find("5.obj"), std::string::npos) << msg;
  EXPECT_NE(msg.find("dangling"), std::string::npos) << msg;
}

TEST(Dataset, AMeshFileIsOnePoseNotAList) {
  const std::string dir = PoseFolder(GridMesh(2, 2));
  Result<Dataset> d = LoadDataset(dir + "/2.obj");
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->num_poses(), 1);
  EXPECT_EQ(d->files[0], dir + "/2.obj");
}

}  // namespace
}  // namespace glass
