// The paper's evaluation metrics (GLASS supplement, Sec. "Metrics"), on poses of one topology.
// Shapes are compared after the authors' per-shape normalisation: each shape centred on its
// bounding box and scaled to unit bounding-box diagonal (NormalizeEach).
#pragma once

#include <vector>

#include "common/enum_names.h"
#include "common/mesh.h"
#include "common/status.h"

namespace glass {

// How Coverage and Novelty compare two normalised poses (issue 14's diagnostic of orientation).
enum class Alignment {
  kNone,  // as normalised: the paper's metric, in which a pose's global orientation counts
  // The generated pose rotated about its centroid onto the holdout pose's centroid by the
  // least-squares rotation (Kabsch; proper, det +1) before the distance. Orientation no longer
  // counts, as in the ARAP energy; each pose keeps its own box's scale (NormalizeEach), which a
  // rotation changes, so a rotated copy is 0 only when the rotation keeps the box's diagonal
  // (e.g. a quarter turn about an axis). The rotation minimises the squared distances, not the
  // mean distance the metric reports.
  kRigid,
};

inline const EnumNames<Alignment>& AlignmentNames() {
  static const EnumNames<Alignment> names = {{"none", Alignment::kNone},
                                             {"rigid", Alignment::kRigid}};
  return names;
}

// The scale each pose is brought to before MeshSmoothness, which scales as 1/length.
enum class SmoothnessScale {
  // Unit bounding-box diagonal (NormalizeEach, the authors' input normalisation): the paper's
  // metric. It scores a pose by its extent as well as its curvature: per pose it is the
  // scale-free value below times diagonal/√area, so a compact pose (a small box for its area)
  // scores smoother than the same surface stretched out.
  kDiagonal,
  // Unit surface area: MeshSmoothness × √area, the surfaces' curvature alone, blind to rotation
  // and to how the pose fills its box (issue 14's diagnostic of the smoothness targets).
  kArea,
};

inline const EnumNames<SmoothnessScale>& SmoothnessScaleNames() {
  static const EnumNames<SmoothnessScale> names = {{"diagonal", SmoothnessScale::kDiagonal},
                                                   {"area", SmoothnessScale::kArea}};
  return names;
}

// Every pose (#V×3) centred on its own bounding box and scaled to unit diagonal.
std::vector<MatrixX3d> NormalizeEach(const std::vector<MatrixX3d>& poses);

// Mean per-vertex Euclidean distance (1/#V) Σ_v ‖a_v − b_v‖ of two poses (#V×3 each).
double MeanVertexDistance(const MatrixX3d& a, const MatrixX3d& b);

struct CoverageResult {
  double coverage = 0.0;           // mean over the holdout of the distance to its nearest generated
  std::vector<double> nearest;     // per holdout shape: that distance
  std::vector<int> nearest_index;  // per holdout shape: the generated shape attaining it
};

// Coverage of `holdout` by `generated` (both #V×3 poses of one topology, raw units; each is
// normalised with NormalizeEach first): mean over s ∈ holdout of min over g ∈ generated of
// MeanVertexDistance(s, g). 0 when every holdout shape is among the generated ones. Exact; the
// search visits candidates in order of a cheap lower bound and abandons a candidate as soon as
// its partial sum exceeds the best so far, on `threads` threads (0 = all cores). Errors on empty
// sets or mismatched vertex counts. alignment kRigid aligns each generated pose onto each holdout
// pose first (Alignment).
Result<CoverageResult> Coverage(const std::vector<MatrixX3d>& holdout,
                                const std::vector<MatrixX3d>& generated, int threads = 0,
                                Alignment alignment = Alignment::kNone);

// For each pose of `queries`, MeanVertexDistance to its nearest pose of `set` (every pose #V×3,
// already normalised by NormalizeEach, one vertex count; an empty set gives 0 for every query):
// Coverage's exact search as normalised, without its copies, for callers that keep a normalised
// set (augment/orientation).
std::vector<double> NearestDistances(const std::vector<MatrixX3d>& queries,
                                     const std::vector<MatrixX3d>& set, int threads = 1);

// How far a generated set leaves its landmarks, in Coverage's units (NormalizeEach, then
// MeanVertexDistance): the issue-14 control that tells new poses from near-copies.
struct NoveltyResult {
  int copies = 0;        // generated shapes within 1e-9 of a landmark (the landmarks themselves)
  double median = 0.0;   // median over the other generated shapes of the nearest-landmark distance
  double max = 0.0;      // the largest such distance
  double spacing = 0.0;  // median over the landmarks of the distance to the nearest other one
};
// generated, landmarks: #V×3 poses of one topology (raw units); ≥ 2 landmarks. With no shape
// beyond the copies, median and max are 0. Errors and alignment as Coverage.
Result<NoveltyResult> Novelty(const std::vector<MatrixX3d>& generated,
                              const std::vector<MatrixX3d>& landmarks, int threads = 0,
                              Alignment alignment = Alignment::kNone);

// Mesh smoothness of one pose V (#V×3) with faces F: ½ Σ_i ‖(ΔV)_i‖ with Δ = M⁻¹L the
// area-normalised cotangent Laplace–Beltrami operator (L the cotangent Laplacian, M the
// barycentric vertex areas), on the pose as given (callers normalise).
double MeshSmoothness(const MatrixX3d& V, const MatrixX3i& F);
// The mean of MeshSmoothness over the poses, each brought to `scale` first (kDiagonal:
// NormalizeEach(poses), the paper's metric).
double MeanMeshSmoothness(const std::vector<MatrixX3d>& poses, const MatrixX3i& F,
                          SmoothnessScale scale = SmoothnessScale::kDiagonal);

// How a set's poses fill their boxes: per pose its extent BoundingBoxDiagonal / √(surface area)
// (scale- and translation-free; a turn can change it), the factor between the two smoothness
// scales: MeshSmoothness at kDiagonal = extent × MeshSmoothness at kArea, pose by pose.
struct ExtentSummary {
  double min = 0.0, median = 0.0, mean = 0.0, max = 0.0;
};
// poses: #V×3 of faces F; a pose of zero area (collapsed) is left out, and a set without any
// other gives zeros.
ExtentSummary PoseExtents(const std::vector<MatrixX3d>& poses, const MatrixX3i& F);

// The frames of a dense path (each #V×3) resampled to `count` frames equally spaced in arc length
// (arc length: the sum of MeanVertexDistance between consecutive dense frames; each kept frame is
// the dense frame nearest its arc-length position). Endpoints included; count ≥ 2.
std::vector<MatrixX3d> ResampleByArcLength(const std::vector<MatrixX3d>& dense, int count);

// Standard deviation of MeanVertexDistance between consecutive frames (population form).
double ConsecutiveDistanceStd(const std::vector<MatrixX3d>& frames);

}  // namespace glass
