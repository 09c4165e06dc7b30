// The built-in default dataset: a valid closed, outward-oriented mesh in five distinct poses.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <map>

#include "io/dataset.h"
#include "shapes/tentacle.h"
#include "solvers/arap_energy.h"

namespace glass {
namespace {

double SignedVolume(const MatrixX3d& V, const MatrixX3i& F) {
  double v = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    v += V.row(F(f, 0)).dot(V.row(F(f, 1)).cross(V.row(F(f, 2)))) / 6.0;
  return v;
}

TEST(TentaclePoses, ClosedOrientedManifoldInFiveDistinctPoses) {
  const PoseSet set = TentaclePoses();
  ASSERT_EQ(set.poses.size(), 5u);
  ASSERT_EQ(set.names.size(), 5u);
  EXPECT_EQ(set.poses[0].rows(), 49 * 16 + 2);
  EXPECT_EQ(set.F.rows(), 2 * (set.poses[0].rows() - 2));  // closed genus 0: F = 2V − 4
  // Every directed edge once, and its reverse once: closed and consistently oriented.
  std::map<std::pair<int, int>, int> directed;
  for (Eigen::Index f = 0; f < set.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{set.F(f, k), set.F(f, (k + 1) % 3)}];
  for (const auto& [e, n] : directed) {
    EXPECT_EQ(n, 1);
    EXPECT_EQ(directed.count({e.second, e.first}), 1u);
  }
  const ArapEnergy straight(set.poses[0], set.F);
  for (size_t p = 0; p < set.poses.size(); ++p) {
    EXPECT_TRUE(set.poses[p].allFinite());
    EXPECT_GT(SignedVolume(set.poses[p], set.F), 0.0) << set.names[p];  // outward
    if (p == 0) continue;
    // A bent pose: not a rigid copy of the straight one, but a gentle deformation of it.
    const double e = straight.RelativeValue(set.poses[p]);
    EXPECT_GT(e, 1e-4) << set.names[p];
    EXPECT_LT(e, 0.2) << set.names[p];
  }
}

TEST(TentaclePoses, PassesDatasetValidationWhenWritten) {
  const PoseSet set = TentaclePoses(9, 8);
  std::vector<std::string> files;
  const std::string dir = ::testing::TempDir() + "/tentacle";
  std::filesystem::create_directories(dir);
  for (size_t p = 0; p < set.poses.size(); ++p) {
    files.push_back(dir + "/" + set.names[p] + ".obj");
    ASSERT_TRUE(WriteMesh(files.back(), {set.poses[p], set.F}).ok());
  }
  Result<Dataset> d = LoadDatasetFiles(files);
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->num_vertices(), 9 * 8 + 2);
  EXPECT_TRUE(d->warnings.empty());
}

// Ten pairs, `steps` poses each, named by pair and t; along each pair the pose leaves the first
// landmark and nears the second monotonically, and every one is a gentle bend of the straight
// pose, distinct from every landmark.
TEST(TentacleBetweenPoses, SlerpedJointsRunMonotonicallyFromOneLandmarkToTheOther) {
  const PoseSet landmarks = TentaclePoses();
  const PoseSet between = TentacleBetweenPoses(3);
  ASSERT_EQ(between.poses.size(), 30u);
  ASSERT_EQ(between.names.size(), 30u);
  EXPECT_EQ(between.names[0], "straight-curl-0.25");
  EXPECT_EQ(between.names[29], "s-bend-twist-bend-0.75");
  EXPECT_TRUE(between.F == landmarks.F);
  EXPECT_EQ(TentacleBetweenPoses(1).poses.size(), 10u);
  auto dist = [](const MatrixX3d& a, const MatrixX3d& b) {
    return (a - b).rowwise().norm().mean();
  };
  const ArapEnergy straight(landmarks.poses[0], landmarks.F);
  int i = 0;
  for (int a = 0; a < 5; ++a)
    for (int b = a + 1; b < 5; ++b) {
      double from_a = 0, to_b = dist(landmarks.poses[a], landmarks.poses[b]);
      for (int k = 0; k < 3; ++k, ++i) {
        const MatrixX3d& P = between.poses[i];
        const double da = dist(P, landmarks.poses[a]), db = dist(P, landmarks.poses[b]);
        EXPECT_GT(da, from_a) << between.names[i];
        EXPECT_LT(db, to_b) << between.names[i];
        from_a = da;
        to_b = db;
        for (const MatrixX3d& L : landmarks.poses) EXPECT_GT(dist(P, L), 0.05) << between.names[i];
        EXPECT_LT(straight.RelativeValue(P), 0.2) << between.names[i];
      }
    }
}

}  // namespace
}  // namespace glass
