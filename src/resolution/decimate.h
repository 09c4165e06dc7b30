// Decimation that keeps a vertex SUBSET (GLASS "High-resolution projection"): OpenMesh's
// Decimater with halfedge collapses onto existing vertices (no vertex moves), scored by quadrics
// and guarded against normal flips. The index map low-res vertex → original vertex lets every
// pose of a dataset be decimated identically and low-res results be carried back (transfer.h).
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"

namespace glass {

struct DecimationOptions {
  int target_vertices = 1000;            // vertices of the result
  double max_normal_deviation_deg = 60;  // a collapse may not turn any face normal further
};

struct Decimation {
  Mesh low;                      // #v×3 positions (a subset of the input's), #f×3 faces
  std::vector<int> to_original;  // #v: low-res vertex k is input vertex to_original[k], ascending
};

// Decimates `mesh` (#V×3, #F×3). Fails with a clear message when the input is not a manifold
// triangulation OpenMesh can represent (the faces it rejects are counted), when the target is not
// below the input's vertex count or cannot be reached, or when the result is not a valid manifold
// triangulation. Vertices in no face of the input are kept (in no face; they count towards the
// target): nothing can be collapsed into them, and the transfer then carries them back exactly.
Result<Decimation> DecimateKeepingVertices(const Mesh& mesh, const DecimationOptions& options);

// The low-res version of a pose of the same mesh: rows to_original of `pose` (#V×3).
MatrixX3d RestrictToSubset(const MatrixX3d& pose, const std::vector<int>& to_original);

// Map files: one original vertex index per line, line k for low-res vertex k ('#' comments).
Status WriteIndexMap(const std::string& path, const std::vector<int>& to_original);
Result<std::vector<int>> ReadIndexMap(const std::string& path);

}  // namespace glass
