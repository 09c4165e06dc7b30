// Normalisation (centre + uniform scale) as an explicit, recorded transform, so results computed
// on normalised meshes can be written back in the input's units.
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"

namespace glass {

// x_normalised = (x − center) · scale, for every vertex x (a row of #V×3 positions).
struct Normalization {
  Eigen::RowVector3d center = Eigen::RowVector3d::Zero();  // subtracted first
  double scale = 1.0;                                      // then multiplied; > 0

  MatrixX3d Apply(const MatrixX3d& V) const;    // V: #V×3 in input units → normalised
  MatrixX3d Inverse(const MatrixX3d& V) const;  // V: #V×3 normalised → input units
  // {"center": [x, y, z], "scale": s}, doubles written losslessly.
  std::string ToJson() const;
  static Result<Normalization> FromJson(const std::string& text, const std::string& name);
};

// Centre on the bounding box of V (#V×3) and scale its diagonal to `diagonal` (the authors' unit
// bounding-box diagonal). Fails on an empty or zero-size box.
Result<Normalization> FitBoundingBox(const MatrixX3d& V, double diagonal = 1.0);
// The same over the union of several poses (one transform for a whole dataset, so relative
// placement and size between poses survive).
Result<Normalization> FitBoundingBox(const std::vector<MatrixX3d>& poses, double diagonal = 1.0);

}  // namespace glass
