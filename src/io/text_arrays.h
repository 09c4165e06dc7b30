// Small text files of numbers: vertex-index lists and position lists (the handle files of
// `glass deform`), and codes.csv. '#' starts a comment; blank lines are ignored.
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

// The comma-separated fields of one CSV line (no quoting: glass's CSV fields hold no commas).
std::vector<std::string> SplitCsvLine(const std::string& line);

// codes.csv, the one schema of every file of latent codes (glass augment's final codes, glass
// sample / interpolate / encode): a header "id,z_0,…,z_{K-1}", then one row per shape, its id (a
// run's shape id, or a mesh's file stem; no commas) and its code, numbers lossless.
struct Codes {
  std::vector<std::string> ids;  // #shapes
  Eigen::MatrixXd Z;             // #shapes×K
};
std::string FormatCodesCsv(const Codes& codes);
// Error names `origin` and the line: a header other than the schema's, a row with the wrong
// number of fields, a field that is not a finite number.
Result<Codes> ParseCodesCsv(const std::string& text, const std::string& origin);

}  // namespace glass
