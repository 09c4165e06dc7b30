// Discrete-geometry operators on a triangle mesh: edges, one-rings, edge weights, the cotangent
// Laplacian and vertex areas. Everything works on non-manifold and open meshes (an edge may border
// one, two or more triangles).
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <string>
#include <vector>

#include "common/enum_names.h"
#include "common/mesh.h"
#include "common/status.h"

namespace glass {

// Edge weights of the ARAP energy and the Laplacian.
enum class WeightType {
  // w_ij = max(0, ½(cot α_ij + cot β_ij)), the default: clamping keeps the energy's quadratic part
  // PSD on meshes with obtuse triangles.
  kCotangentClamped,
  kCotangent,  // ½(cot α_ij + cot β_ij), may be negative
  kUniform,    // 1 for every edge
  // Floater's mean-value weights (tan(θ/2) summed over the two corners at i) / |v_i − v_j|, the
  // authors' choice. NOT symmetric: w_ij ≠ w_ji.
  kMeanValue,
};

// "cotan" (clamped), "cotan-raw", "uniform", "mean-value".
const EnumNames<WeightType>& WeightTypeNames();
Result<WeightType> WeightTypeFromName(const std::string& name);
const char* WeightTypeName(WeightType type);

// Undirected edges and one-rings in compressed (CSR) form. For vertex i its neighbours are
// ring[ring_offsets[i] .. ring_offsets[i+1]), sorted ascending; ring_edge gives, for the same
// slots, the index of the undirected edge in `edges`.
struct MeshTopology {
  int num_vertices = 0;
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> edges;  // #E×2, edges(e,0) < edges(e,1)
  std::vector<int> ring_offsets;                                 // #V+1
  std::vector<int> ring;                                         // 2#E neighbour indices
  std::vector<int> ring_edge;                                    // 2#E edge indices

  int degree(int i) const { return ring_offsets[i + 1] - ring_offsets[i]; }
  int num_edges() const { return static_cast<int>(edges.rows()); }
};

// Builds edges and one-rings. Isolated vertices (in no face) get an empty ring. Degenerate faces
// contribute the edges between their distinct corners.
MeshTopology BuildTopology(int num_vertices, const MatrixX3i& F);

// Whether every face index of F (#F×3) lies in [0, #V) and V (#V×3) is finite: what any structure
// built on (V, F) needs before it reads V by F. The error names `name`.
Status CheckMeshIndices(const MatrixX3d& V, const MatrixX3i& F, const std::string& name);

// Whether V (#V×3) with faces F (#F×3) can serve as an ARAP rest pose: at least one face,
// CheckMeshIndices, and no degenerate (collinear or coincident) triangle, whose cotangent or
// mean-value weights would be NaN and make every energy NaN. The error names `name` and the
// first bad face.
Status CheckRestMesh(const MatrixX3d& V, const MatrixX3i& F, const std::string& name);

// #E×2 directed edge weights: W(e,0) = w_ij and W(e,1) = w_ji for edge e = (i, j) of a topology.
using EdgeWeightMatrix = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

// Edge weights of (V #V×3 positions, F #F×3 faces) on `topo` (built from F). Degenerate triangles
// (zero area) contribute nothing.
EdgeWeightMatrix EdgeWeights(const MatrixX3d& V, const MatrixX3i& F, const MeshTopology& topo,
                             WeightType type);

// The #V×#V weighted graph Laplacian L with L_ij = −(w_ij + w_ji)/2 for i ≠ j and
// L_ii = −Σ_{j≠i} L_ij, symmetric; positive semidefinite for non-negative weights (sign convention:
// xᵀ L x = ½ Σ_i Σ_j ½(w_ij + w_ji) ‖x_i − x_j‖² ≥ 0). With cotangent weights this is the usual
// cotangent Laplacian (not area-normalised).
Eigen::SparseMatrix<double> WeightedLaplacian(const MeshTopology& topo, const EdgeWeightMatrix& W);

// Cotangent Laplacian of (V, F), PSD convention as above, raw (unclamped) cotangent weights.
Eigen::SparseMatrix<double> CotangentLaplacian(const MatrixX3d& V, const MatrixX3i& F);

enum class AreaType {
  kBarycentric,  // a third of each incident triangle's area
  kVoronoi,      // mixed Voronoi areas (Meyer et al. 2003): Voronoi cells, obtuse triangles split
};

// Per-vertex areas (#V), summing to the surface area for either type.
Eigen::VectorXd VertexAreas(const MatrixX3d& V, const MatrixX3i& F,
                            AreaType type = AreaType::kBarycentric);

// Number of connected components of the vertex graph and, per vertex, its component id.
int ConnectedComponents(const MeshTopology& topo, std::vector<int>* component);

}  // namespace glass
