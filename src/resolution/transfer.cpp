#include "resolution/transfer.h"

namespace glass {

Result<HighResTransfer> HighResTransfer::Create(const Mesh& rest,
                                                const std::vector<int>& to_original,
                                                const MatrixX3i& low_faces, WeightType weights) {
  if (to_original.empty()) return InvalidArgument("transfer: empty index map");
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(rest.V, rest.F, to_original, weights);
  if (!s.ok()) return Status(s.status().code(), "transfer: " + s.status().message());
  HighResTransfer t;
  t.rest_ = rest.V;
  t.to_original_ = to_original;
  t.solver_ = std::make_unique<LocalGlobalSolver>(std::move(s).value());
  if (low_faces.rows() > 0) {
    const int m = static_cast<int>(to_original.size());
    if (low_faces.minCoeff() < 0 || low_faces.maxCoeff() >= m)
      return InvalidArgument("transfer: low-res face index out of range for the map's " +
                             std::to_string(m) + " vertices");
    MatrixX3d low_rest(m, 3);
    for (int k = 0; k < m; ++k) low_rest.row(k) = rest.V.row(to_original[k]);
    t.low_energy_ = std::make_unique<ArapEnergy>(low_rest, low_faces, weights);
    // Multi-source breadth-first search from the constrained vertices over the high-res graph.
    const MeshTopology& topo = t.solver_->energy().topology();
    t.nearest_low_.assign(topo.num_vertices, -1);
    std::vector<int> queue;
    for (int k = 0; k < m; ++k) {
      t.nearest_low_[to_original[k]] = k;
      queue.push_back(to_original[k]);
    }
    for (size_t h = 0; h < queue.size(); ++h) {
      const int i = queue[h];
      for (int k = topo.ring_offsets[i]; k < topo.ring_offsets[i + 1]; ++k)
        if (t.nearest_low_[topo.ring[k]] < 0) {
          t.nearest_low_[topo.ring[k]] = t.nearest_low_[i];
          queue.push_back(topo.ring[k]);
        }
    }
  }
  return t;
}

SolveReport HighResTransfer::Transfer(const MatrixX3d& low, MatrixX3d* high,
                                      const TransferOptions& options) {
  if (low.rows() != num_low()) {
    SolveReport rep;
    rep.status = InvalidArgument("transfer: low-res mesh has " + std::to_string(low.rows()) +
                                 " vertices, the map has " + std::to_string(num_low()));
    return rep;
  }
  *high = rest_;
  LocalGlobalOptions o;
  o.anderson_depth = 5;
  o.stop = StopRule::kRelativeChange;
  o.tolerance = options.tolerance;
  o.max_iterations = options.max_iterations;
  if (!low_energy_) return solver_->Solve(low, high, o);
  ArapEnergy::Rotations low_rotations, seed(rest_.rows(), Eigen::Matrix3d::Identity());
  low_energy_->FitRotations(low, &low_rotations);
  for (size_t v = 0; v < nearest_low_.size(); ++v)
    if (nearest_low_[v] >= 0) seed[v] = low_rotations[nearest_low_[v]];
  return solver_->Solve(low, high, o, &seed);
}

}  // namespace glass
