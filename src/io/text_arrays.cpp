#include "io/text_arrays.h"

#include <charconv>
#include <cmath>
#include <sstream>

#include "common/format.h"
#include "io/atomic_file.h"

namespace glass {

namespace {

// Lines with comments stripped, each with its 1-based number.
std::vector<std::pair<int, std::string>> ContentLines(const std::string& text) {
  std::vector<std::pair<int, std::string>> out;
  std::istringstream in(text);
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") != std::string::npos) out.emplace_back(number, line);
  }
  return out;
}

}  // namespace

Result<std::vector<int>> ReadIndexFile(const std::string& path) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  std::vector<int> out;
  for (const auto& [number, line] : ContentLines(*text)) {
    std::istringstream ls(line);
    std::string tok;
    while (ls >> tok) {
      long long v;
      auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
      if (r.ec != std::errc() || r.ptr != tok.data() + tok.size() || v < 0 || v > INT32_MAX)
        return ParseError(path + ":" + std::to_string(number) + ": bad vertex index '" + tok + "'");
      out.push_back(static_cast<int>(v));
    }
  }
  if (out.empty()) return ParseError(path + ": no vertex indices");
  return out;
}

Result<MatrixX3d> ReadPositionFile(const std::string& path) {
  Result<std::string> text = ReadFileToString(path);
  if (!text.ok()) return text.status();
  const auto lines = ContentLines(*text);
  if (lines.empty()) return ParseError(path + ": no positions");
  MatrixX3d X(static_cast<Eigen::Index>(lines.size()), 3);
  for (size_t r = 0; r < lines.size(); ++r) {
    std::istringstream ls(lines[r].second);
    std::vector<std::string> tok;
    std::string t;
    while (ls >> t) tok.push_back(t);
    const std::string where = path + ":" + std::to_string(lines[r].first) + ": ";
    if (tok.size() != 3)
      return ParseError(where + "expected 3 numbers (x y z), got " + std::to_string(tok.size()));
    for (int c = 0; c < 3; ++c) {
      double v;
      auto res = std::from_chars(tok[c].data(), tok[c].data() + tok[c].size(), v);
      if (res.ec != std::errc() || res.ptr != tok[c].data() + tok[c].size())
        return ParseError(where + "bad number '" + tok[c] + "'");
      if (!std::isfinite(v)) return ParseError(where + "non-finite coordinate");
      X(r, c) = v;
    }
  }
  return X;
}

Status WritePositionFile(const std::string& path, const MatrixX3d& X) {
  std::string out;
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    for (int c = 0; c < 3; ++c) {
      if (c) out.push_back(' ');
      out.append(FormatNumber(X(r, c)));
    }
    out.push_back('\n');
  }
  return WriteFileAtomic(path, out);
}

}  // namespace glass
