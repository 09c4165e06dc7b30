#include "eval/evaluate.h"

namespace glass {

namespace {

template <class F>
void VisitInterpolation(const char* prefix, InterpolationMetrics& m, F&& f) {
  const std::string p = prefix;
  f(p + "_pairs", m.pairs);
  f(p + "_frame_std", m.frame_std);
  f(p + "_arap", m.arap);
  f(p + "_smoothness", m.smoothness);
}

}  // namespace

void MethodMetrics::Write(ConfigNode* node) const {
  MethodMetrics m = *this;
  node->Write("generated_count", m.generated);
  node->Write("holdout_count", m.holdout);
  node->Write("alignment", std::string(EnumName(m.alignment, AlignmentNames())));
  node->Write("coverage", m.coverage);
  node->Write("coverage_nearest", m.coverage_nearest);
  node->Write("smoothness_scale",
              std::string(EnumName(m.smoothness_scale, SmoothnessScaleNames())));
  node->Write("generation_smoothness", m.generation_smoothness);
  node->Write("extent_min", m.extent.min);
  node->Write("extent_median", m.extent.median);
  node->Write("extent_mean", m.extent.mean);
  node->Write("extent_max", m.extent.max);
  if (m.has_landmarks) {
    node->Write("landmarks_coverage", m.landmarks_coverage);
    node->Write("novelty_copies", m.novelty.copies);
    node->Write("novelty_median", m.novelty.median);
    node->Write("novelty_max", m.novelty.max);
    node->Write("landmark_spacing", m.novelty.spacing);
  }
  if (!m.has_interpolation) return;
  auto write = [&](const std::string& key, auto& value) { node->Write(key, value); };
  VisitInterpolation("interpolation", m.interpolation, write);
  VisitInterpolation("extrapolation", m.extrapolation, write);
  node->Write("landmark_reconstruction", m.landmark_reconstruction);
  node->Write("landmark_reconstruction_max", m.landmark_reconstruction_max);
}

Status MethodMetrics::Read(ConfigNode& node) {
  Status s = Status::Ok();
  auto read = [&](const std::string& key, auto& value) {
    if (s.ok()) s = node.Read(key, &value);
  };
  read("generated_count", generated);
  read("holdout_count", holdout);
  std::string align;  // absent from metrics.json files made before it existed: none
  read("alignment", align);
  std::string valid;
  alignment = Alignment::kNone;
  if (s.ok() && !align.empty() && !FindEnum(align, AlignmentNames(), &alignment, &valid))
    s = InvalidArgument(node.where() + ": alignment = '" + align + "' is not one of " + valid);
  read("coverage", coverage);
  coverage_nearest.clear();  // absent from files made before session 16
  read("coverage_nearest", coverage_nearest);
  std::string scale;  // absent from metrics.json files made before session 26: diagonal
  read("smoothness_scale", scale);
  smoothness_scale = SmoothnessScale::kDiagonal;
  if (s.ok() && !scale.empty() &&
      !FindEnum(scale, SmoothnessScaleNames(), &smoothness_scale, &valid))
    s = InvalidArgument(node.where() + ": smoothness_scale = '" + scale + "' is not one of " +
                        valid);
  read("generation_smoothness", generation_smoothness);
  extent = ExtentSummary{};  // absent from files made before session 26: zeros
  read("extent_min", extent.min);
  read("extent_median", extent.median);
  read("extent_mean", extent.mean);
  read("extent_max", extent.max);
  // Written only with landmarks (and absent from metrics.json files made before issue 14).
  landmarks_coverage = -1.0;  // absent keys leave the value as it is
  read("landmarks_coverage", landmarks_coverage);
  read("novelty_copies", novelty.copies);
  read("novelty_median", novelty.median);
  read("novelty_max", novelty.max);
  read("landmark_spacing", novelty.spacing);
  has_landmarks = landmarks_coverage >= 0.0;
  if (!has_landmarks) landmarks_coverage = 0.0;
  interpolation.pairs = 0;
  VisitInterpolation("interpolation", interpolation, read);
  VisitInterpolation("extrapolation", extrapolation, read);
  read("landmark_reconstruction", landmark_reconstruction);
  read("landmark_reconstruction_max", landmark_reconstruction_max);
  has_interpolation = interpolation.pairs > 0;
  return s;
}

Result<MethodMetrics> EvaluateMethod(const std::vector<MatrixX3d>& generated, const MatrixX3i& F,
                                     const std::vector<MatrixX3d>& holdout, const ShapeVae* model,
                                     const std::vector<MatrixX3d>& landmarks, int threads,
                                     const InterpolationOptions& interpolation, Alignment alignment,
                                     SmoothnessScale smoothness_scale) {
  if (generated.empty()) return InvalidArgument("evaluation: the generated set is empty");
  MethodMetrics m;
  m.generated = static_cast<int>(generated.size());
  m.holdout = static_cast<int>(holdout.size());
  m.alignment = alignment;
  m.smoothness_scale = smoothness_scale;
  Result<CoverageResult> cov = Coverage(holdout, generated, threads, alignment);
  if (!cov.ok()) return cov.status();
  m.coverage = cov->coverage;
  m.coverage_nearest = cov->nearest;
  m.generation_smoothness = MeanMeshSmoothness(generated, F, smoothness_scale);
  m.extent = PoseExtents(generated, F);
  if (landmarks.size() >= 2) {
    Result<CoverageResult> own = Coverage(holdout, landmarks, threads, alignment);
    if (!own.ok()) return own.status();
    Result<NoveltyResult> nov = Novelty(generated, landmarks, threads, alignment);
    if (!nov.ok()) return nov.status();
    m.landmarks_coverage = own->coverage;
    m.novelty = *nov;
    m.has_landmarks = true;
  }
  if (model && landmarks.size() >= 2) {
    for (bool extrapolate : {false, true}) {
      InterpolationOptions o = interpolation;
      o.extrapolate = extrapolate;
      o.smoothness_scale = smoothness_scale;
      Result<InterpolationMetrics> r = InterpolationScores(*model, landmarks, o);
      if (!r.ok()) return r.status();
      (extrapolate ? m.extrapolation : m.interpolation) = *r;
    }
    Result<std::vector<double>> rec = LandmarkReconstruction(*model, landmarks);
    if (!rec.ok()) return rec.status();
    for (double e : *rec) {
      m.landmark_reconstruction += e / static_cast<double>(rec->size());
      m.landmark_reconstruction_max = std::max(m.landmark_reconstruction_max, e);
    }
    m.has_interpolation = true;
  }
  return m;
}

}  // namespace glass
