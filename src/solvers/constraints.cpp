#include "solvers/constraints.h"

#include <string>

namespace glass {

Status ValidateConstraints(int num_vertices, const std::vector<int>& fixed,
                           const MatrixX3d* targets) {
  std::vector<char> seen(num_vertices, 0);
  for (int v : fixed) {
    if (v < 0 || v >= num_vertices)
      return InvalidArgument("constraint vertex " + std::to_string(v) + " out of range [0, " +
                             std::to_string(num_vertices) + ")");
    if (seen[v]++)
      return InvalidArgument("constraint vertex " + std::to_string(v) + " listed twice");
  }
  if (targets) {
    if (targets->rows() != static_cast<Eigen::Index>(fixed.size()))
      return InvalidArgument("got " + std::to_string(targets->rows()) + " target positions for " +
                             std::to_string(fixed.size()) + " constrained vertices");
    if (!targets->allFinite()) return InvalidArgument("target positions contain NaN or Inf");
  }
  return Status::Ok();
}

Status ApplyConstraints(const std::vector<int>& fixed, const MatrixX3d& targets, MatrixX3d* X,
                        int num_vertices) {
  if (X->rows() != num_vertices)
    return InvalidArgument("initial guess has " + std::to_string(X->rows()) + " rows, mesh has " +
                           std::to_string(num_vertices) + " vertices");
  GLASS_RETURN_IF_ERROR(ValidateConstraints(num_vertices, fixed, &targets));
  if (!X->allFinite()) return InvalidArgument("initial guess contains NaN or Inf");
  for (size_t k = 0; k < fixed.size(); ++k) X->row(fixed[k]) = targets.row(k);
  return Status::Ok();
}

ConstraintSet ConstraintSet::Build(const MeshTopology& topo, const std::vector<int>& fixed,
                                   bool gauge) {
  const int n = topo.num_vertices;
  ConstraintSet s;
  s.fixed = fixed;
  std::vector<char> is_constrained(n, 0);
  for (int v : fixed) is_constrained[v] = 1;
  std::vector<int> component;
  const int nc = ConnectedComponents(topo, &component);
  std::vector<char> anchored(nc, 0);
  for (int v : fixed) anchored[component[v]] = 1;
  for (int v = 0; v < n && gauge; ++v)
    if (!anchored[component[v]]) {
      anchored[component[v]] = 1;
      s.gauge.push_back(v);
      is_constrained[v] = 1;
    }
  s.constrained = s.fixed;
  s.constrained.insert(s.constrained.end(), s.gauge.begin(), s.gauge.end());
  s.free_slot.assign(n, -1);
  for (int v = 0; v < n; ++v)
    if (!is_constrained[v]) {
      s.free_slot[v] = static_cast<int>(s.free.size());
      s.free.push_back(v);
    }
  return s;
}

}  // namespace glass
