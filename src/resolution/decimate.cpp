#include "resolution/decimate.h"

#include <unordered_set>

// OpenMesh's property containers trip GCC 12's -Wmaybe-uninitialized inside their templates
// (false positive in /usr/include/OpenMesh); keep the build warning-clean without hiding ours.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <algorithm>
#include <iostream>
#include <numeric>

#include "io/atomic_file.h"
#include "io/text_arrays.h"

namespace glass {

namespace {

struct DoubleTraits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

}  // namespace

Result<Decimation> DecimateKeepingVertices(const Mesh& mesh, const DecimationOptions& options) {
  const int n = static_cast<int>(mesh.V.rows());
  if (options.target_vertices < 4)
    return InvalidArgument("decimation: target of " + std::to_string(options.target_vertices) +
                           " vertices is too small (need at least 4)");
  if (options.target_vertices >= n)
    return InvalidArgument("decimation: target of " + std::to_string(options.target_vertices) +
                           " vertices is not below the mesh's " + std::to_string(n));
  if (mesh.F.rows() > 0 && (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= n))
    return InvalidArgument("decimation: a face index is out of range [0, " + std::to_string(n) +
                           ")");
  if (!mesh.V.allFinite()) return InvalidArgument("decimation: positions contain NaN or Inf");
  // OpenMesh asserts instead of failing on some non-manifold input (a face repeating a vertex, a
  // directed edge used twice): reject those here with the face named. The same pass marks the
  // vertices in a face (the others are kept, see below).
  std::unordered_set<uint64_t> directed;
  std::vector<char> in_a_face(n, 0);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c)
      return InvalidArgument("decimation: not a manifold: face " + std::to_string(f) +
                             " repeats a vertex (a degenerate face)");
    in_a_face[a] = in_a_face[b] = in_a_face[c] = 1;
    for (int k = 0; k < 3; ++k) {
      const uint64_t u = static_cast<uint32_t>(mesh.F(f, k)),
                     v = static_cast<uint32_t>(mesh.F(f, (k + 1) % 3));
      if (!directed.insert(u << 32 | v).second)
        return InvalidArgument("decimation: not a manifold: edge " + std::to_string(u) + "-" +
                               std::to_string(v) + " of face " + std::to_string(f) +
                               " is used twice in one direction (non-manifold or inconsistently "
                               "oriented faces)");
    }
  }
  OMesh om;
  std::vector<OMesh::VertexHandle> vh(n);
  for (int i = 0; i < n; ++i)
    vh[i] = om.add_vertex(OMesh::Point(mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2)));
  int rejected = 0, first = -1;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    // OpenMesh prints a line per rejected face; the count below is what the caller needs.
    std::streambuf* saved = std::cerr.rdbuf(nullptr);
    const auto fh = om.add_face(vh[mesh.F(f, 0)], vh[mesh.F(f, 1)], vh[mesh.F(f, 2)]);
    std::cerr.rdbuf(saved);
    if (!fh.is_valid()) {
      if (rejected++ == 0) first = static_cast<int>(f);
    }
  }
  if (rejected > 0)
    return InvalidArgument(
        "decimation: mesh is not a manifold triangulation: " + std::to_string(rejected) +
        " face(s) rejected by OpenMesh (first: face " + std::to_string(first) +
        "), so it cannot be decimated");
  OpenMesh::VPropHandleT<int> original;
  om.add_property(original);
  for (int i = 0; i < n; ++i) om.property(original, vh[i]) = i;
  om.request_face_normals();
  om.update_face_normals();

  OpenMesh::Decimater::DecimaterT<OMesh> decimater(om);
  OpenMesh::Decimater::ModQuadricT<OMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<OMesh>::Handle flipping;
  decimater.add(quadric);
  decimater.add(flipping);
  decimater.module(quadric).unset_max_err();
  decimater.module(flipping).set_max_normal_deviation(options.max_normal_deviation_deg);
  if (!decimater.initialize())
    return InvalidArgument("decimation: OpenMesh decimater failed to initialise");
  decimater.decimate_to(static_cast<size_t>(options.target_vertices));
  om.garbage_collection();
  const int reached = static_cast<int>(om.n_vertices());
  if (reached != options.target_vertices)
    return InvalidArgument("decimation: target of " + std::to_string(options.target_vertices) +
                           " vertices is unreachable (stopped at " + std::to_string(reached) +
                           " without breaking the mesh)");

  // Renumber by original index so the subset keeps the input's order.
  std::vector<int> orig(reached);
  for (int k = 0; k < reached; ++k) orig[k] = om.property(original, OMesh::VertexHandle(k));
  std::vector<int> order(reached);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return orig[a] < orig[b]; });
  std::vector<int> new_index(reached);
  Decimation d;
  d.to_original.resize(reached);
  d.low.V.resize(reached, 3);
  for (int k = 0; k < reached; ++k) {
    new_index[order[k]] = k;
    d.to_original[k] = orig[order[k]];
    d.low.V.row(k) = mesh.V.row(d.to_original[k]);
  }
  d.low.F.resize(static_cast<Eigen::Index>(om.n_faces()), 3);
  int f = 0;
  for (auto fh : om.faces()) {
    int c = 0;
    for (auto v : om.fv_range(fh)) d.low.F(f, c++) = new_index[v.idx()];
    ++f;
  }
  // Validity: every vertex in a face, every edge in at most two faces, no repeated corner.
  std::vector<int> used(reached, 0);
  for (Eigen::Index r = 0; r < d.low.F.rows(); ++r) {
    const auto t = d.low.F.row(r);
    if (t(0) == t(1) || t(1) == t(2) || t(0) == t(2))
      return InvalidArgument("decimation: result has a degenerate face");
    for (int c = 0; c < 3; ++c) ++used[t(c)];
  }
  for (auto v : om.vertices())
    if (!om.is_manifold(v))
      return InvalidArgument("decimation: result is not a manifold triangulation (vertex " +
                             std::to_string(orig[v.idx()]) + ")");
  // A vertex in no face of the input (an unreferenced vertex) has no edge to collapse, so it is
  // kept, in no face, like the input's; any other vertex left in no face is a broken result.
  for (int k = 0; k < reached; ++k)
    if (used[k] == 0 && in_a_face[d.to_original[k]])
      return InvalidArgument("decimation: result has an isolated vertex (input vertex " +
                             std::to_string(d.to_original[k]) + ")");
  return d;
}

MatrixX3d RestrictToSubset(const MatrixX3d& pose, const std::vector<int>& to_original) {
  MatrixX3d out(static_cast<Eigen::Index>(to_original.size()), 3);
  for (size_t k = 0; k < to_original.size(); ++k) out.row(k) = pose.row(to_original[k]);
  return out;
}

Status WriteIndexMap(const std::string& path, const std::vector<int>& to_original) {
  std::string s =
      "# glass decimation map: line k (after this header) = original index of low-res vertex k\n";
  for (int v : to_original) s += std::to_string(v) + "\n";
  return WriteFileAtomic(path, s);
}

Result<std::vector<int>> ReadIndexMap(const std::string& path) {
  Result<std::vector<int>> r = ReadIndexFile(path);
  if (!r.ok()) return r.status();
  std::vector<int> sorted = *r;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end())
    return ParseError(path + ": map lists an original vertex twice (not a subset)");
  return r;
}

}  // namespace glass
