// High-resolution transfer (GLASS "High-resolution projection"): given the high-res rest mesh, the
// decimation map and a deformed low-res mesh, the high-res mesh minimising E(· | high-res rest)
// with the mapped vertices held at the low-res positions. One factorisation per rest mesh (the
// constrained local-global system), reused for every shape transferred. Each transfer starts from
// rotations fitted on the low-res shape and handed to every high-res vertex from its nearest
// constrained vertex (graph distance), so one global step already lands close and accelerated
// local-global needs few iterations.
#pragma once

#include <memory>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/arap_energy.h"
#include "solvers/local_global.h"

namespace glass {

struct TransferOptions {
  // Anderson-accelerated local-global stops at this relative energy change or the iteration cap
  // (reaching the cap is reported, the result kept). 1e-4 because the error against the true
  // high-res pose stops improving there (measured, 1000-vertex subsets: horse 7.763e-4 of the
  // diagonal at 1e-4 vs 7.762e-4 at 1e-8; cat 2.650e-3 vs 2.658e-3), at a third of the time.
  double tolerance = 1e-4;
  int max_iterations = 500;
};

class HighResTransfer {
 public:
  // rest: high-res rest mesh (#V×3, #F×3); to_original: low-res vertex k → rest vertex
  // (distinct); low_faces: the low-res triangulation (#f×3), used to fit the low-res rotations
  // that seed each transfer (empty: start from the rest pose's rotations).
  static Result<HighResTransfer> Create(const Mesh& rest, const std::vector<int>& to_original,
                                        const MatrixX3i& low_faces = MatrixX3i(),
                                        WeightType weights = WeightType::kCotangentClamped);

  // low: deformed low-res positions (#to_original×3). high receives the high-res mesh (#V×3).
  SolveReport Transfer(const MatrixX3d& low, MatrixX3d* high, const TransferOptions& options = {});

  int num_low() const { return static_cast<int>(to_original_.size()); }

 private:
  HighResTransfer() = default;
  MatrixX3d rest_;
  std::vector<int> to_original_;
  std::unique_ptr<LocalGlobalSolver> solver_;
  std::unique_ptr<ArapEnergy> low_energy_;  // low-res rest ARAP (rotation fits); null: no faces
  std::vector<int> nearest_low_;            // high-res vertex → nearest low-res vertex
};

}  // namespace glass
