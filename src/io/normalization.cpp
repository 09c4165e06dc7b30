#include "io/normalization.h"

#include <charconv>
#include <cmath>
#include <regex>

namespace glass {

MatrixX3d Normalization::Apply(const MatrixX3d& V) const {
  return (V.rowwise() - center) * scale;
}

MatrixX3d Normalization::Inverse(const MatrixX3d& V) const {
  return (V / scale).rowwise() + center;
}

namespace {
std::string Num(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}
}  // namespace

std::string Normalization::ToJson() const {
  return "{\"center\": [" + Num(center(0)) + ", " + Num(center(1)) + ", " + Num(center(2)) +
         "], \"scale\": " + Num(scale) + "}";
}

Result<Normalization> Normalization::FromJson(const std::string& text, const std::string& name) {
  static const std::regex re(
      R"(\{\s*"center"\s*:\s*\[\s*([^,\s]+)\s*,\s*([^,\s]+)\s*,\s*([^\]\s]+)\s*\]\s*,\s*"scale"\s*:\s*([^\s}]+)\s*\})");
  std::smatch m;
  if (!std::regex_search(text, m, re))
    return ParseError(name + ": expected {\"center\": [x, y, z], \"scale\": s}");
  Normalization n;
  double v[4];
  for (int k = 0; k < 4; ++k) {
    const std::string s = m[k + 1].str();
    auto r = std::from_chars(s.data(), s.data() + s.size(), v[k]);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v[k]))
      return ParseError(name + ": bad number '" + s + "'");
  }
  n.center << v[0], v[1], v[2];
  n.scale = v[3];
  if (!(n.scale > 0)) return ParseError(name + ": scale must be positive");
  return n;
}

Result<Normalization> FitBoundingBox(const std::vector<MatrixX3d>& poses, double diagonal) {
  Eigen::RowVector3d lo = Eigen::RowVector3d::Constant(INFINITY);
  Eigen::RowVector3d hi = Eigen::RowVector3d::Constant(-INFINITY);
  for (const MatrixX3d& V : poses) {
    if (V.rows() == 0) continue;
    lo = lo.cwiseMin(V.colwise().minCoeff());
    hi = hi.cwiseMax(V.colwise().maxCoeff());
  }
  if (!(hi.array() >= lo.array()).all())
    return InvalidArgument("normalisation: no vertices to fit a bounding box to");
  const double diag = (hi - lo).norm();
  if (!(diag > 0) || !std::isfinite(diag))
    return InvalidArgument("normalisation: bounding box has zero or non-finite size");
  Normalization n;
  n.center = 0.5 * (lo + hi);
  n.scale = diagonal / diag;
  return n;
}

Result<Normalization> FitBoundingBox(const MatrixX3d& V, double diagonal) {
  return FitBoundingBox(std::vector<MatrixX3d>{V}, diagonal);
}

}  // namespace glass
