// Fixed-vertex constraint sets shared by the deformation solvers.
#pragma once

#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "solvers/geometry.h"

namespace glass {

// Checks constraint indices (in range, no repeats) and, if given, the targets (#fixed×3, finite).
Status ValidateConstraints(int num_vertices, const std::vector<int>& fixed,
                           const MatrixX3d* targets);

// Checks an initial guess X (#V×3, finite) and the targets against `fixed`, then writes the
// targets into X's fixed rows: the common start of every constrained solve.
Status ApplyConstraints(const std::vector<int>& fixed, const MatrixX3d& targets, MatrixX3d* X,
                        int num_vertices);

// The split of vertices into constrained and free ones. A connected component with no fixed
// vertex gets its first vertex pinned (a "gauge" vertex, held where the initial guess puts it):
// ARAP is invariant to translating a component, so this removes the null space without changing
// the minimum energy.
struct ConstraintSet {
  std::vector<int> fixed;        // user constraints, in the user's order
  std::vector<int> gauge;        // pinned vertices of otherwise unconstrained components
  std::vector<int> constrained;  // fixed then gauge
  std::vector<int> free;         // the other vertices, ascending
  std::vector<int> free_slot;    // vertex → index in `free`, or -1

  // Requires ValidateConstraints(topo.num_vertices, fixed, nullptr) to pass. With `gauge`, one
  // vertex of each component without a fixed vertex is pinned (the rigid motions); without it
  // (a proximal problem, whose proximity term removes them) every unfixed vertex is free.
  static ConstraintSet Build(const MeshTopology& topo, const std::vector<int>& fixed,
                             bool gauge = true);
};

}  // namespace glass
