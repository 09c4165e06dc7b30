#include "io/text_arrays.h"

#include <cassert>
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
      if (!ParseNumber(tok[c], &v)) return ParseError(where + "bad number '" + tok[c] + "'");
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

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1)
    out.push_back(line.substr(start, comma - start));
  out.push_back(line.substr(start));
  return out;
}

std::string FormatCodesCsv(const Codes& codes) {
  assert(codes.ids.size() == static_cast<size_t>(codes.Z.rows()));
  std::string text = "id";
  for (Eigen::Index k = 0; k < codes.Z.cols(); ++k) text += ",z_" + std::to_string(k);
  text += "\n";
  for (Eigen::Index i = 0; i < codes.Z.rows(); ++i) {
    text += codes.ids[i];
    for (Eigen::Index k = 0; k < codes.Z.cols(); ++k) text += "," + FormatNumber(codes.Z(i, k));
    text += "\n";
  }
  return text;
}

Result<Codes> ParseCodesCsv(const std::string& text, const std::string& origin) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    rows.push_back(SplitCsvLine(line));
  }
  if (rows.empty()) return ParseError(origin + ": empty (expected the header id,z_0,…)");
  const std::vector<std::string>& header = rows[0];
  const size_t K = header.size() - 1;
  bool schema = header[0] == "id" && K >= 1;
  for (size_t k = 0; schema && k < K; ++k) schema = header[k + 1] == "z_" + std::to_string(k);
  if (!schema) return ParseError(origin + ": line 1: expected the header id,z_0,…,z_{K-1}");
  Codes codes;
  codes.Z.resize(static_cast<Eigen::Index>(rows.size() - 1), static_cast<Eigen::Index>(K));
  for (size_t r = 1; r < rows.size(); ++r) {
    const std::string where = origin + ": line " + std::to_string(r + 1);
    if (rows[r].size() != K + 1)
      return ParseError(where + ": " + std::to_string(rows[r].size()) + " fields, the header has " +
                        std::to_string(K + 1));
    codes.ids.push_back(rows[r][0]);
    for (size_t k = 0; k < K; ++k) {
      const std::string& f = rows[r][k + 1];
      double v;
      if (!ParseNumber(f, &v) || !std::isfinite(v))
        return ParseError(where + ": z_" + std::to_string(k) + " '" + f + "' is not a finite number");
      codes.Z(static_cast<Eigen::Index>(r - 1), static_cast<Eigen::Index>(k)) = v;
    }
  }
  return codes;
}

}  // namespace glass
