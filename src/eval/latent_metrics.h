// The paper's metrics that need a model (GLASS supplement): interpolation and extrapolation
// between landmark pairs in latent space, and DFaust-style keyframe interpolation of a sequence.
#pragma once

#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "eval/metrics.h"
#include "vae/shape_vae.h"

namespace glass {

struct InterpolationOptions {
  int dense_steps = 1000;    // linear steps in latent space per pair
  int frames = 30;           // kept, equally spaced in arc length
  bool extrapolate = false;  // the same length beyond each endpoint instead of between them
  // The frames' scale for their smoothness (kDiagonal: the paper's metric).
  SmoothnessScale smoothness_scale = SmoothnessScale::kDiagonal;
};

struct InterpolationMetrics {
  int pairs = 0;
  // Mean over pairs of the standard deviation of consecutive-frame distances (NormalizeEach'd
  // frames, mean per-vertex distance): 0 for a path of constant speed in shape space.
  double frame_std = 0.0;
  // Mean over pairs and frames of ½(E_rel(frame | a) + E_rel(frame | b)), a and b the landmarks.
  double arap = 0.0;
  // Mean MeanMeshSmoothness of the frames, at the options' smoothness_scale.
  double smoothness = 0.0;
};

// How well `model` reconstructs each landmark (each #V×3, the model's topology): the mean vertex
// distance between D(E(L)) (the code mean) and L, over L's bounding-box diagonal; one per
// landmark.
Result<std::vector<double>> LandmarkReconstruction(const ShapeVae& model,
                                                   const std::vector<MatrixX3d>& landmarks);

// Every pair of `landmarks` (each #V×3, the model's topology): codes a = E(A), b = E(B); the
// decoded path z(t) = a + t(b − a), t ∈ [0, 1] (or t ∈ [1, 2] from B and t ∈ [−1, 0] from A,
// both counted, with extrapolate). Errors on fewer than two landmarks or a topology mismatch.
Result<InterpolationMetrics> InterpolationScores(const ShapeVae& model,
                                                 const std::vector<MatrixX3d>& landmarks,
                                                 const InterpolationOptions& options = {});

struct SequenceMetrics {
  int excluded = 0;  // frames between keyframes that were predicted
  // Mean over excluded frames of the mean per-vertex distance between the interpolated decode
  // and the true frame, over the true frame's bounding-box diagonal.
  double interpolation_error = 0.0;
  // The same for D(E(frame)) of the excluded frames.
  double reconstruction_error = 0.0;
};

// DFaust-style: `keyframes` (ascending indices into `sequence`, ≥ 2) are the landmarks; every
// frame strictly between two keyframes k0 < t < k1 is predicted as D(lerp(E(k0), E(k1),
// (t − k0)/(k1 − k0))).
Result<SequenceMetrics> SequenceScores(const ShapeVae& model,
                                       const std::vector<MatrixX3d>& sequence,
                                       const std::vector<int>& keyframes);

}  // namespace glass
