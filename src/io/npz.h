// shapes.npz: a set of shapes of one triangulation as one numpy archive (numpy.load reads it),
// written by glass augment / sample / interpolate beside their mesh files.
//   shapes  N×V×3 float64 (C order: shape, vertex, xyz)
//   faces   F×3 int32 (0-based vertex indices)
//   ids     N int64 (a run's shape ids; 0…N−1 for sample and interpolate)
// A zip of uncompressed .npy files (format 1.0, little-endian). This module owns the format.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"

namespace glass {

struct ShapeArrays {
  std::vector<MatrixX3d> shapes;  // N poses, each #V×3
  MatrixX3i F;                    // #F×3
  std::vector<int64_t> ids;       // N
};

// `shapes` with ids 0…N−1 (a run's shape ids, and the numbering of sample and interpolate).
ShapeArrays NumberedShapes(std::vector<MatrixX3d> shapes, const MatrixX3i& F);

// Writes `path` atomically (temp + rename). Errors: shapes of different sizes, ids not one per
// shape, an archive beyond the zip format's 4 GiB (without zip64), or the write itself.
Status WriteShapesNpz(const std::string& path, const ShapeArrays& arrays);
// Reads an archive WriteShapesNpz wrote (uncompressed entries shapes, faces, ids); errors name the
// file and the problem.
Result<ShapeArrays> ReadShapesNpz(const std::string& path);

}  // namespace glass
