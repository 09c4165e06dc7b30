#include "io/normalization.h"

#include <cctype>
#include <charconv>
#include <cmath>

#include "common/format.h"

namespace glass {

MatrixX3d Normalization::Apply(const MatrixX3d& V) const { return (V.rowwise() - center) * scale; }

MatrixX3d Normalization::Inverse(const MatrixX3d& V) const {
  return (V / scale).rowwise() + center;
}

namespace {
std::string Num(double v) { return FormatNumber(v); }
}  // namespace

std::string Normalization::ToJson() const {
  return "{\"center\": [" + Num(center(0)) + ", " + Num(center(1)) + ", " + Num(center(2)) +
         "], \"scale\": " + Num(scale) + "}";
}

Result<Normalization> Normalization::FromJson(const std::string& text, const std::string& name) {
  const Status bad = ParseError(name + ": expected {\"center\": [x, y, z], \"scale\": s}");
  size_t pos = 0;
  // Moves past `token` (after optional white space); false if it is not next.
  auto expect = [&](const std::string& token) {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    if (text.compare(pos, token.size(), token) != 0) return false;
    pos += token.size();
    return true;
  };
  auto number = [&](double* v) {
    while (pos < text.size() && std::isspace(static_cast<unsigned char>(text[pos]))) ++pos;
    auto r = std::from_chars(text.data() + pos, text.data() + text.size(), *v);
    if (r.ec != std::errc() || !std::isfinite(*v)) return false;
    pos = static_cast<size_t>(r.ptr - text.data());
    return true;
  };
  Normalization n;
  if (!expect("{") || !expect("\"center\"") || !expect(":") || !expect("[")) return bad;
  for (int c = 0; c < 3; ++c)
    if (!number(&n.center(c)) || !expect(c < 2 ? "," : "]")) return bad;
  if (!expect(",") || !expect("\"scale\"") || !expect(":") || !number(&n.scale) || !expect("}"))
    return bad;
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
