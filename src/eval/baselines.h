// Augmentation baselines of the paper's Table 1 that make shapes from the landmarks alone (no
// model): "+Interp." (linear vertex interpolation), "+Interp.+Energy" (each interpolant moved to
// a minimiser of its ARAP energies to both endpoints) and ARAP shape interpolation (Alexa et al.
// 2000, on triangles). A VAE trained on landmarks + these shapes is the baseline model.
#pragma once

#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "io/config.h"

namespace glass {

// The interpolation parameters of `count` shapes spread over the pairs (i < j) of `landmarks`
// landmarks: pair p gets ⌊count/P⌋ or one more, at t = k/(n+1), k = 1..n.
struct InterpolationSample {
  int a = 0, b = 0;  // landmark indices
  double t = 0.0;    // 0 at a, 1 at b
};
std::vector<InterpolationSample> InterpolationSamples(int landmarks, int count);

// (1 − t) A + t B for every sample. landmarks: each #V×3.
std::vector<MatrixX3d> LinearInterpolants(const std::vector<MatrixX3d>& landmarks, int count);

// Each linear interpolant X₀ at t moved to a local minimiser of (1 − t)E(X | A) + tE(X | B) by
// local-global iterations (both energies' rotations fitted, the global step on the weighted sum
// of Laplacians) from X₀, to a relative change of 1e-6 or 200 iterations. Weighted: the plain
// sum has one minimiser for every t (measured: all interpolants of a pair became one shape).
Result<std::vector<MatrixX3d>> EnergyInterpolants(const std::vector<MatrixX3d>& landmarks,
                                                  const MatrixX3i& F, int count);

// As-rigid-as-possible interpolation: per face the deformation gradient A → B (edge frame with
// the normal) is split by polar decomposition R·S; at t the face's target is slerp(I, R, t)·
// ((1 − t)I + tS) applied to its edges in A, and the vertex positions are the area-weighted
// least-squares fit of all faces' edges, centred at the interpolated centroid.
Result<std::vector<MatrixX3d>> ArapInterpolants(const std::vector<MatrixX3d>& landmarks,
                                                const MatrixX3i& F, int count);

enum class ShapeBaseline { kInterp, kInterpEnergy, kArapInterp };
// Names on the command line and in glass compare: interp, interp-energy, arap-interp.
const EnumNames<ShapeBaseline>& ShapeBaselineNames();
// `count` shapes of one of the three baselines above.
Result<std::vector<MatrixX3d>> BaselineShapes(ShapeBaseline method,
                                              const std::vector<MatrixX3d>& landmarks,
                                              const MatrixX3i& F, int count);

}  // namespace glass
