// The triangle mesh type shared by every module: plain Eigen arrays, exactly as read from a file.
#pragma once

#include <Eigen/Core>

namespace glass {

// Row-major storage so that a vertex (or face) is contiguous and the buffer can be shared with
// torch and written to binary files without copies.
using MatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

struct Mesh {
  MatrixX3d V;  // #V×3 vertex positions, in file order
  MatrixX3i F;  // #F×3 triangles, 0-based indices into V, counter-clockwise seen from outside
};

// The length of the diagonal of the axis-aligned bounding box of V (#V×3, at least one row): the
// scale that the paper's per-shape normalisation divides by, and the project's unit for relative
// distances.
inline double BoundingBoxDiagonal(const MatrixX3d& V) {
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
}

}  // namespace glass
