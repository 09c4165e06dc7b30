// Reading and writing triangle meshes: OBJ, PLY (ASCII, binary little/big endian) and OFF.
//
// The readers are glass's own, not OpenMesh's: they keep the vertex count, the vertex ORDER and the
// face list exactly as in the file, also for non-manifold or non-watertight meshes (OpenMesh's
// TriMesh silently drops faces on complex edges). Every problem is reported with the file name.
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"

namespace glass {

enum class MeshFormat { kObj, kPly, kOff };

// Format from the extension (.obj, .ply, .off; case-insensitive). Unknown extension: error naming
// the file.
Result<MeshFormat> MeshFormatFromPath(const std::string& path);

// True for paths whose extension is one ReadMesh understands.
bool HasMeshExtension(const std::string& path);

struct ReadMeshOptions {
  // Faces with more than three corners are an error unless this is set; then they are split into
  // a fan around their first corner (corner order kept, so orientation is preserved).
  bool triangulate = false;
};

// Reads `path`. Fails, naming the file and the problem, on: unreadable or empty file, unknown
// extension, malformed content (with line number for text formats), NaN/Inf coordinates, face
// indices out of range, faces with fewer than three corners, non-triangle faces (unless
// options.triangulate). Degenerate faces (repeated corner or zero area) are accepted and reported
// in `warnings` if given.
Result<Mesh> ReadMesh(const std::string& path, const ReadMeshOptions& options = {},
                      std::vector<std::string>* warnings = nullptr);

struct WriteMeshOptions {
  bool binary = true;  // PLY only: binary little endian (default) or ASCII
};

// Writes `mesh` to `path` (format from the extension) atomically. Coordinates are written with
// the shortest decimal form that reads back to the same double (text formats) or as IEEE doubles
// (binary PLY), so write→read is lossless.
Status WriteMesh(const std::string& path, const Mesh& mesh, const WriteMeshOptions& options = {});

// Checks `mesh` as ReadMesh does: finite coordinates and face indices in range are errors;
// degenerate faces (a repeated corner, or zero area) are appended to `warnings`. `name` (usually
// the file) prefixes every message.
Status ValidateMesh(const Mesh& mesh, const std::string& name,
                    std::vector<std::string>* warnings = nullptr);

}  // namespace glass
