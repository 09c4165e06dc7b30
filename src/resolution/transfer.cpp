#include "resolution/transfer.h"

namespace glass {

Result<HighResTransfer> HighResTransfer::Create(const Mesh& rest, const std::vector<int>& to_original,
                                                WeightType weights) {
  if (to_original.empty()) return InvalidArgument("transfer: empty index map");
  Result<LocalGlobalSolver> s = LocalGlobalSolver::Create(rest.V, rest.F, to_original, weights);
  if (!s.ok()) return Status(s.status().code(), "transfer: " + s.status().message());
  HighResTransfer t;
  t.rest_ = rest.V;
  t.to_original_ = to_original;
  t.solver_ = std::make_unique<LocalGlobalSolver>(std::move(s).value());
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
  o.tolerance = options.tolerance;
  o.max_iterations = options.max_iterations;
  return solver_->Solve(low, high, o);
}

}  // namespace glass
