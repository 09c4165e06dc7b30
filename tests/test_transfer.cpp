#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "io/dataset.h"
#include "io/mesh_io.h"
#include "resolution/decimate.h"
#include "resolution/transfer.h"
#include "test_util.h"

namespace glass {
namespace {

// Decimate with A as rest, transfer B's low-res vertices back with A's high-res mesh as rest, and
// return the mean per-vertex error against B relative to B's bounding-box diagonal.
double TransferError(const MatrixX3d& A, const MatrixX3d& B, const MatrixX3i& F, int target) {
  DecimationOptions o;
  o.target_vertices = target;
  Result<Decimation> d = DecimateKeepingVertices(Mesh{A, F}, o);
  EXPECT_TRUE(d.ok()) << d.status().message();
  if (!d.ok()) return INFINITY;
  Result<HighResTransfer> t = HighResTransfer::Create(Mesh{A, F}, d->to_original, d->low.F);
  EXPECT_TRUE(t.ok());
  MatrixX3d high;
  const SolveReport r = t->Transfer(RestrictToSubset(B, d->to_original), &high);
  EXPECT_TRUE(r.status.ok()) << r.status.message();
  for (size_t k = 0; k < d->to_original.size(); ++k)
    EXPECT_EQ(high.row(d->to_original[k]), B.row(d->to_original[k]));
  const double diag = BoundingBoxDiagonal(B);
  return (high - B).rowwise().norm().mean() / diag;
}

TEST(Transfer, CactusPoseIsRecoveredFromItsSubsample) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent";
  Result<Dataset> ds = LoadDataset(dir + "/cactus");
  ASSERT_TRUE(ds.ok());
  // Measured 6.4e-5 (pose difference itself: 9.2e-2); bound with margin.
  EXPECT_LT(TransferError(ds->poses[0], ds->poses[5], ds->F, 1000), 2e-4);
}

TEST(Transfer, HorsePoseIsRecoveredFromItsSubsample) {
  const std::string dir = test::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "../shared/data absent";
  Result<Dataset> ds = LoadDataset(dir + "/horse-poses");
  ASSERT_TRUE(ds.ok());
  // Measured 7.8e-4 (pose difference: 7.1e-2).
  EXPECT_LT(TransferError(ds->poses[0], ds->poses[1], ds->F, 1000), 2e-3);
}

TEST(Transfer, SmoothBendOfACgalMeshIsRecovered) {
  Result<Mesh> m = ReadMesh(test::CgalMesh("elephant.off"));
  ASSERT_TRUE(m.ok());
  // A known smooth, nearly isometric deformation: rotation about z by an angle growing along y.
  const double lo = m->V.col(1).minCoeff(), hi = m->V.col(1).maxCoeff();
  MatrixX3d B = m->V;
  for (Eigen::Index i = 0; i < B.rows(); ++i) {
    const double s = (m->V(i, 1) - lo) / (hi - lo);
    B.row(i) =
        m->V.row(i) *
        Eigen::AngleAxisd(0.6 * s * s, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose();
  }
  EXPECT_LT(TransferError(m->V, B, m->F, 600), 2e-3);
}

TEST(TransferBadInput, SizesAndMaps) {
  Result<Mesh> m = ReadMesh(test::CgalMesh("elephant.off"));
  ASSERT_TRUE(m.ok());
  EXPECT_FALSE(HighResTransfer::Create(*m, {}).ok());
  EXPECT_FALSE(HighResTransfer::Create(*m, {0, 99999}).ok());
  Result<HighResTransfer> t = HighResTransfer::Create(*m, {0, 5, 9});
  ASSERT_TRUE(t.ok());
  MatrixX3d high;
  EXPECT_EQ(t->Transfer(MatrixX3d::Zero(2, 3), &high).status.code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace glass
