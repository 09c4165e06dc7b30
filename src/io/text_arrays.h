// Small text files of numbers: vertex-index lists and position lists (the handle files of
// `glass deform`). '#' starts a comment; blank lines are ignored.
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"

namespace glass {

// Whitespace- or newline-separated non-negative integers, e.g. "0 1 2\n17\n".
Result<std::vector<int>> ReadIndexFile(const std::string& path);

// One "x y z" per line; returns #lines×3.
Result<MatrixX3d> ReadPositionFile(const std::string& path);

// Writes rows of X as "x y z" lines (lossless doubles), atomically.
Status WritePositionFile(const std::string& path, const MatrixX3d& X);

}  // namespace glass
