// The orientation an accepted shape joins the set in (issue 14, session 17).
//
// The ARAP energy cannot see a global rotation: E(XQᵀ | W) = E(X | W) for every rotation Q, so a
// shape turned as a whole is exactly as plausible as the shape. A set's landmarks often differ by
// such a turn (the Sumner–Popović cats and lions turn their whole bodies between poses, about
// half of their coverage distances: README, "How much of the coverage is orientation"), and the
// paper's coverage counts it, while the loop's latent steps barely vary it. OrientFarthest shows
// each new articulation in the orientations the landmarks show: among the shape as it is and its
// least-squares rotations onto each landmark, the one farthest from the set.
#pragma once

#include <vector>

#include "common/enum_names.h"
#include "common/mesh.h"

namespace glass {

enum class OrientationMode {
  kKeep,  // every shape as projected (the paper)
  // OrientFarthest against the set so far: the shape as it is or turned onto a landmark; the
  // turned shape is the loop's too (the VAE trains on it, later rounds explore from it).
  kLandmarks,
  // The set written is kLandmarks' choice against the written set, but the loop (training, seeds,
  // codes) keeps every shape as projected: under selection mmr the loop is kKeep's, shape for
  // shape, and only the written copy turns (under farthest the written set also decides which
  // candidate joins).
  kOutput,
};

inline const EnumNames<OrientationMode>& OrientationModeNames() {
  static const EnumNames<OrientationMode> names = {{"keep", OrientationMode::kKeep},
                                                   {"landmarks", OrientationMode::kLandmarks},
                                                   {"output", OrientationMode::kOutput}};
  return names;
}

// X (#V×3) turned about its centroid c by the rotation Q (det +1) that best maps it onto
// `target` (#V×3, same vertices): Q minimises Σ_v ‖(t_v − t̄) − Q(x_v − c)‖² (Kabsch, via
// OptimalRotation), and the result is c + Q(x_v − c): the centroid stays where it was.
MatrixX3d RotateOnto(const MatrixX3d& X, const MatrixX3d& target);

struct Oriented {
  MatrixX3d shape;       // #V×3: X itself or RotateOnto(X, landmarks[landmark])
  MatrixX3d normalized;  // #V×3: NormalizeEach of shape, for the caller's normalised set
  int landmark = -1;     // the landmark it was turned onto; −1: kept as it is
  double distance = 0;   // its nearest distance to the set (NearestDistances' units)
};

// Of X (#V×3, raw units) and RotateOnto(X, L_j) for every landmark L_j (#V×3 each), the pose
// whose normalised copy (NormalizeEach) is farthest from its nearest pose of `set_normalized`
// (the set, each pose normalised; may be empty: X is kept). Ties keep the earlier: X first, then
// the landmarks in order, so a turn is taken only when it reaches farther than the shape itself.
Oriented OrientFarthest(const MatrixX3d& X, const std::vector<MatrixX3d>& landmarks,
                        const std::vector<MatrixX3d>& set_normalized);

}  // namespace glass
