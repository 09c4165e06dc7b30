// High-resolution transfer (GLASS "High-resolution projection"): given the high-res rest mesh, the
// decimation map and a deformed low-res mesh, the high-res mesh minimising E(· | high-res rest)
// with the mapped vertices held at the low-res positions. One factorisation per rest mesh (the
// constrained local-global system), reused for every shape transferred.
#pragma once

#include <memory>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/local_global.h"

namespace glass {

struct TransferOptions {
  // Anderson-accelerated local-global from the rest pose with the constraints substituted; stops
  // at this relative energy change or iteration cap (reaching the cap is reported, the result kept).
  double tolerance = 1e-6;
  int max_iterations = 500;
};

class HighResTransfer {
 public:
  // rest: high-res rest mesh (#V×3, #F×3); to_original: low-res vertex k → rest vertex (distinct).
  static Result<HighResTransfer> Create(const Mesh& rest, const std::vector<int>& to_original,
                                        WeightType weights = WeightType::kCotangentClamped);

  // low: deformed low-res positions (#to_original×3). high receives the high-res mesh (#V×3).
  SolveReport Transfer(const MatrixX3d& low, MatrixX3d* high, const TransferOptions& options = {});

  int num_low() const { return static_cast<int>(to_original_.size()); }

 private:
  HighResTransfer() = default;
  MatrixX3d rest_;
  std::vector<int> to_original_;
  std::unique_ptr<LocalGlobalSolver> solver_;
};

}  // namespace glass
