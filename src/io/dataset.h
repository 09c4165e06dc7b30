// A dataset: meshes of one subject in several poses sharing ONE triangulation (same vertex count,
// same vertex order, same face list).
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "io/mesh_io.h"

namespace glass {

struct DatasetOptions {
  bool triangulate = false;  // fan-triangulate polygon faces instead of rejecting them
  // In a folder, files without a mesh extension are errors when set; otherwise they are listed
  // in the dataset's warnings (never silently skipped).
  bool strict_extensions = false;
};

struct Dataset {
  std::vector<std::string> files;     // source path of each pose, in load order
  MatrixX3i F;                        // #F×3 faces shared by every pose
  std::vector<MatrixX3d> poses;       // each #V×3, vertex order as in the files
  std::vector<std::string> warnings;  // degenerate faces, ignored non-mesh files, ...

  int num_poses() const { return static_cast<int>(poses.size()); }
  int num_vertices() const { return poses.empty() ? 0 : static_cast<int>(poses[0].rows()); }
  Mesh mesh(int k) const { return {poses[k], F}; }
};

// Loads `path`: a folder (every mesh file in it, in natural name order: 2.obj before 10.obj; a
// dangling link in it is an error), one mesh file (.obj, .ply, .off), or a
// text file listing one mesh path per line (relative paths resolve against the list's folder;
// '#' starts a comment). Fails, naming the file(s) and the problem, on: missing or empty folder,
// unreadable/empty/malformed files, unknown extensions in a list, NaN/Inf, out-of-range indices,
// non-triangle faces (unless options.triangulate), and poses whose vertex count, face count or face
// list differ from the first file's.
Result<Dataset> LoadDataset(const std::string& path, const DatasetOptions& options = {});

// As LoadDataset, from an explicit list of mesh files (kept in the given order).
Result<Dataset> LoadDatasetFiles(const std::vector<std::string>& files,
                                 const DatasetOptions& options = {});

// Checks that `mesh` (read from `name`) has the triangulation of `reference` (read from
// `reference_name`): same vertex count, face count and face list, each face the reference's or
// a cyclic rotation of its corners (the same oriented triangle; callers keep the reference's F).
Status CheckSameTopology(const Mesh& mesh, const std::string& name, const MatrixX3i& reference_F,
                         Eigen::Index reference_num_vertices, const std::string& reference_name);

// "2.obj" < "10.obj": digit runs compare by value.
bool NaturalLess(const std::string& a, const std::string& b);

}  // namespace glass
