// The paper's metrics of one method at once (Tables 1, 2 and the supplement's extrapolation):
// what glass eval prints and glass compare tabulates.
#pragma once

#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "eval/latent_metrics.h"
#include "eval/metrics.h"
#include "io/config.h"
#include "vae/shape_vae.h"

namespace glass {

struct MethodMetrics {
  int generated = 0;                       // shapes in the generated set
  int holdout = 0;                         // shapes in the holdout
  Alignment alignment = Alignment::kNone;  // of every distance below (coverage, novelty)
  double coverage = 0.0;                   // Coverage(holdout, generated)
  std::vector<double> coverage_nearest;    // per holdout shape: its distance to the generated set
  // Of every smoothness below (generation, interpolation, extrapolation): kDiagonal, the paper's.
  SmoothnessScale smoothness_scale = SmoothnessScale::kDiagonal;
  double generation_smoothness = 0.0;  // MeanMeshSmoothness(generated, F, smoothness_scale)
  ExtentSummary extent;                // PoseExtents(generated, F)
  bool has_interpolation = false;      // a model and ≥ 2 landmarks were given
  InterpolationMetrics interpolation;  // between landmark pairs in latent space
  InterpolationMetrics extrapolation;  // beyond them, the same length
  // LandmarkReconstruction of the model (with has_interpolation): mean and worst landmark.
  double landmark_reconstruction = 0.0;
  double landmark_reconstruction_max = 0.0;
  // With ≥ 2 landmarks (model or not): Coverage(holdout, landmarks), the "do nothing" control a
  // method must beat, and how far the generated set leaves the landmarks (Novelty).
  bool has_landmarks = false;
  double landmarks_coverage = 0.0;
  NoveltyResult novelty;

  // JSON keys as glass eval writes them (coverage, generation_smoothness, interpolation_arap,
  // landmark_reconstruction, …).
  void Write(ConfigNode* node) const;
  Status Read(ConfigNode& node);
};

// generated and holdout: shapes (each #V×3) of faces F; with `model` and ≥ 2 `landmarks`
// (the model's topology) also the interpolation and extrapolation scores; with ≥ 2 landmarks
// the landmarks' own coverage and the novelty. threads and alignment (of the coverages and the
// novelty) as Coverage; smoothness_scale is every smoothness's (it replaces interpolation's own).
Result<MethodMetrics> EvaluateMethod(const std::vector<MatrixX3d>& generated, const MatrixX3i& F,
                                     const std::vector<MatrixX3d>& holdout, const ShapeVae* model,
                                     const std::vector<MatrixX3d>& landmarks, int threads = 0,
                                     const InterpolationOptions& interpolation = {},
                                     Alignment alignment = Alignment::kNone,
                                     SmoothnessScale smoothness_scale = SmoothnessScale::kDiagonal);

}  // namespace glass
