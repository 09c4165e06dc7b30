// MethodMetrics' JSON (what glass eval writes and glass compare reads back) and EvaluateMethod's
// smoothness scale.
#include <gtest/gtest.h>

#include "eval/evaluate.h"
#include "shapes/primitives.h"
#include "test_util.h"

namespace glass {
namespace {

TEST(MethodMetrics, WriteThenReadKeepsTheScaleAndAlignment) {
  MethodMetrics m;
  m.generated = 7;
  m.holdout = 2;
  m.alignment = Alignment::kRigid;
  m.smoothness_scale = SmoothnessScale::kArea;
  m.coverage = 0.25;
  m.coverage_nearest = {0.125, 0.375};
  m.generation_smoothness = 1234.5;
  m.extent = {1.25, 1.5, 1.625, 2.0};
  ConfigNode node;
  m.Write(&node);
  Result<ConfigNode> parsed = ConfigNode::Parse(node.Dump(), "metrics.json");
  ASSERT_TRUE(parsed.ok());
  MethodMetrics back;
  ASSERT_TRUE(back.Read(*parsed).ok());
  EXPECT_EQ(back.generated, 7);
  EXPECT_EQ(back.alignment, Alignment::kRigid);
  EXPECT_EQ(back.smoothness_scale, SmoothnessScale::kArea);
  EXPECT_EQ(back.generation_smoothness, 1234.5);
  EXPECT_EQ(back.coverage_nearest, m.coverage_nearest);
  EXPECT_EQ(back.extent.min, 1.25);
  EXPECT_EQ(back.extent.median, 1.5);
  EXPECT_EQ(back.extent.mean, 1.625);
  EXPECT_EQ(back.extent.max, 2.0);
}

TEST(MethodMetrics, AFileWithoutASmoothnessScaleIsThePapersDiagonal) {
  // metrics.json files written before session 26 have no smoothness_scale.
  Result<ConfigNode> node = ConfigNode::Parse(
      R"({"generated_count": 3, "holdout_count": 1, "coverage": 0.5, "generation_smoothness": 9})",
      "old.json");
  ASSERT_TRUE(node.ok());
  MethodMetrics m;
  m.smoothness_scale = SmoothnessScale::kArea;
  ASSERT_TRUE(m.Read(*node).ok());
  EXPECT_EQ(m.smoothness_scale, SmoothnessScale::kDiagonal);
  EXPECT_EQ(m.generation_smoothness, 9.0);
  EXPECT_EQ(m.extent.max, 0.0);  // nor extents
}

TEST(MethodMetrics, AnUnknownSmoothnessScaleIsAnErrorNamingIt) {
  Result<ConfigNode> node = ConfigNode::Parse(
      R"({"generated_count": 3, "holdout_count": 1, "smoothness_scale": "volume"})", "bad.json");
  ASSERT_TRUE(node.ok());
  MethodMetrics m;
  const Status s = m.Read(*node);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("smoothness_scale = 'volume' is not one of diagonal, area"),
            std::string::npos)
      << s.message();
}

TEST(EvaluateMethod, SmoothnessScaleSetsTheGenerationSmoothnessAndTheExtentsAreReported) {
  const Mesh egg = EggMesh(6, 0.5, 0.0, 0.2);
  const std::vector<MatrixX3d> set = {egg.V, test::Perturb(egg.V, 0.01, 1), 3.0 * egg.V};
  for (SmoothnessScale scale : {SmoothnessScale::kDiagonal, SmoothnessScale::kArea}) {
    Result<MethodMetrics> m =
        EvaluateMethod(set, egg.F, {egg.V}, nullptr, {}, 1, {}, Alignment::kNone, scale);
    ASSERT_TRUE(m.ok()) << m.status().message();
    EXPECT_EQ(m->smoothness_scale, scale);
    EXPECT_DOUBLE_EQ(m->generation_smoothness, MeanMeshSmoothness(set, egg.F, scale));
    EXPECT_DOUBLE_EQ(m->extent.median, PoseExtents(set, egg.F).median);  // at either scale
    EXPECT_GT(m->extent.min, 0.0);
  }
}

}  // namespace
}  // namespace glass
