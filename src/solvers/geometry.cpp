#include "solvers/geometry.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace glass {

const EnumNames<WeightType>& WeightTypeNames() {
  static const EnumNames<WeightType> names = {{"cotan", WeightType::kCotangentClamped},
                                              {"cotan-raw", WeightType::kCotangent},
                                              {"uniform", WeightType::kUniform},
                                              {"mean-value", WeightType::kMeanValue}};
  return names;
}

Result<WeightType> WeightTypeFromName(const std::string& name) {
  WeightType w;
  std::string valid;
  if (FindEnum(name, WeightTypeNames(), &w, &valid)) return w;
  return InvalidArgument("unknown weight type '" + name + "' (expected " + valid + ")");
}

const char* WeightTypeName(WeightType type) { return EnumName(type, WeightTypeNames()); }

Status CheckMeshIndices(const MatrixX3d& V, const MatrixX3i& F, const std::string& name) {
  if (F.rows() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    return InvalidArgument(name + ": a face index is out of range [0, " + std::to_string(V.rows()) +
                           ") (smallest " + std::to_string(F.minCoeff()) + ", largest " +
                           std::to_string(F.maxCoeff()) + ")");
  if (!V.allFinite()) return InvalidArgument(name + ": rest positions contain NaN or Inf");
  return Status::Ok();
}

Status CheckRestMesh(const MatrixX3d& V, const MatrixX3i& F, const std::string& name) {
  if (F.rows() == 0)
    return InvalidArgument(name + ": the mesh has no faces (ARAP needs triangles)");
  if (V.rows() == 0) return InvalidArgument(name + ": the mesh has no vertices");
  GLASS_RETURN_IF_ERROR(CheckMeshIndices(V, F, name));
  const double diag = BoundingBoxDiagonal(V);
  if (!(diag > 0) || !std::isfinite(diag))
    return InvalidArgument(name + ": the mesh has no extent (all vertices coincide)");
  // Twice the area against the squared diagonal: below 1e-12 a triangle's angles are lost to
  // rounding and its cotangents are Inf or NaN.
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const double area2 = (b - a).cross(c - a).norm();
    if (!(area2 > 1e-12 * diag * diag))
      return InvalidArgument(name + ": face " + std::to_string(f) + " (vertices " +
                             std::to_string(F(f, 0)) + ", " + std::to_string(F(f, 1)) + ", " +
                             std::to_string(F(f, 2)) +
                             ") is degenerate (collinear or coincident corners); ARAP weights "
                             "are undefined on it");
  }
  return Status::Ok();
}

MeshTopology BuildTopology(int num_vertices, const MatrixX3i& F) {
  std::vector<std::pair<int, int>> pairs;
  pairs.reserve(3 * F.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3);
      if (a != b) pairs.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());

  MeshTopology t;
  t.num_vertices = num_vertices;
  t.edges.resize(static_cast<Eigen::Index>(pairs.size()), 2);
  std::vector<int> degree(num_vertices, 0);
  for (size_t e = 0; e < pairs.size(); ++e) {
    t.edges(e, 0) = pairs[e].first;
    t.edges(e, 1) = pairs[e].second;
    ++degree[pairs[e].first];
    ++degree[pairs[e].second];
  }
  t.ring_offsets.assign(num_vertices + 1, 0);
  for (int i = 0; i < num_vertices; ++i) t.ring_offsets[i + 1] = t.ring_offsets[i] + degree[i];
  t.ring.resize(t.ring_offsets.back());
  t.ring_edge.resize(t.ring_offsets.back());
  std::vector<int> fill(t.ring_offsets.begin(), t.ring_offsets.end() - 1);
  // Edges are sorted by (min, max): vertex v first meets its lower neighbours a (edges (a, v),
  // ascending a < v), then its higher ones (edges (v, b), ascending b), so rings come out sorted.
  for (size_t e = 0; e < pairs.size(); ++e) {
    const int a = pairs[e].first, b = pairs[e].second;
    t.ring[fill[a]] = b;
    t.ring_edge[fill[a]++] = static_cast<int>(e);
    t.ring[fill[b]] = a;
    t.ring_edge[fill[b]++] = static_cast<int>(e);
  }
  return t;
}

namespace {

// Slot of neighbour j in the ring of i, or -1.
int RingSlot(const MeshTopology& t, int i, int j) {
  const auto b = t.ring.begin() + t.ring_offsets[i], e = t.ring.begin() + t.ring_offsets[i + 1];
  const auto it = std::lower_bound(b, e, j);
  return (it != e && *it == j) ? static_cast<int>(it - t.ring.begin()) : -1;
}

// Adds `w` to the directed weight w_ij.
void AddDirected(const MeshTopology& t, EdgeWeightMatrix* W, int i, int j, double w) {
  const int slot = RingSlot(t, i, j);
  if (slot < 0) return;
  const int e = t.ring_edge[slot];
  (*W)(e, i < j ? 0 : 1) += w;
}

}  // namespace

EdgeWeightMatrix EdgeWeights(const MatrixX3d& V, const MatrixX3i& F, const MeshTopology& topo,
                             WeightType type) {
  EdgeWeightMatrix W = EdgeWeightMatrix::Zero(topo.num_edges(), 2);
  if (type == WeightType::kUniform) {
    W.setOnes();
    return W;
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3), d = F(f, (c + 2) % 3);
      if (a == b || b == d || a == d) break;  // degenerate: no angles
      const Eigen::Vector3d eb = (V.row(b) - V.row(a)).transpose();
      const Eigen::Vector3d ed = (V.row(d) - V.row(a)).transpose();
      const double cross = eb.cross(ed).norm();
      if (cross == 0.0) break;  // zero area: cotangents undefined, contributes nothing
      const double dot = eb.dot(ed);
      if (type == WeightType::kMeanValue) {
        // tan(θ/2) = sin θ / (1 + cos θ) = |eb×ed| / (|eb||ed| + eb·ed), stable for all θ < π.
        const double lb = eb.norm(), ld = ed.norm();
        const double tan_half = cross / (lb * ld + dot);
        AddDirected(topo, &W, a, b, tan_half / lb);
        AddDirected(topo, &W, a, d, tan_half / ld);
      } else {
        // Corner a is opposite edge (b, d).
        const double half_cot = 0.5 * dot / cross;
        AddDirected(topo, &W, b, d, half_cot);
        AddDirected(topo, &W, d, b, half_cot);
      }
    }
  }
  if (type == WeightType::kCotangentClamped) W = W.cwiseMax(0.0);
  return W;
}

Eigen::SparseMatrix<double> WeightedLaplacian(const MeshTopology& topo, const EdgeWeightMatrix& W) {
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(4 * topo.num_edges());
  for (int e = 0; e < topo.num_edges(); ++e) {
    const int i = topo.edges(e, 0), j = topo.edges(e, 1);
    const double w = 0.5 * (W(e, 0) + W(e, 1));
    trip.emplace_back(i, j, -w);
    trip.emplace_back(j, i, -w);
    trip.emplace_back(i, i, w);
    trip.emplace_back(j, j, w);
  }
  Eigen::SparseMatrix<double> L(topo.num_vertices, topo.num_vertices);
  L.setFromTriplets(trip.begin(), trip.end());
  return L;
}

Eigen::SparseMatrix<double> CotangentLaplacian(const MatrixX3d& V, const MatrixX3i& F) {
  const MeshTopology topo = BuildTopology(static_cast<int>(V.rows()), F);
  return WeightedLaplacian(topo, EdgeWeights(V, F, topo, WeightType::kCotangent));
}

Eigen::VectorXd VertexAreas(const MatrixX3d& V, const MatrixX3i& F, AreaType type) {
  Eigen::VectorXd A = Eigen::VectorXd::Zero(V.rows());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
    const Eigen::Vector3d p[3] = {V.row(idx[0]).transpose(), V.row(idx[1]).transpose(),
                                  V.row(idx[2]).transpose()};
    const double area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    if (area == 0.0) continue;
    if (type == AreaType::kBarycentric) {
      for (int c = 0; c < 3; ++c) A(idx[c]) += area / 3.0;
      continue;
    }
    // Corner dot products: > 0 acute, < 0 obtuse.
    double dots[3];
    for (int c = 0; c < 3; ++c) dots[c] = (p[(c + 1) % 3] - p[c]).dot(p[(c + 2) % 3] - p[c]);
    const int obtuse = dots[0] < 0 ? 0 : dots[1] < 0 ? 1 : dots[2] < 0 ? 2 : -1;
    if (obtuse >= 0) {
      for (int c = 0; c < 3; ++c) A(idx[c]) += (c == obtuse ? 0.5 : 0.25) * area;
      continue;
    }
    // Voronoi: vertex c gets (|e_c,c+1|² cot(angle at c+2) + |e_c,c+2|² cot(angle at c+1)) / 8.
    for (int c = 0; c < 3; ++c) {
      const int c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      const double cot1 = dots[c1] / (2.0 * area);
      const double cot2 = dots[c2] / (2.0 * area);
      A(idx[c]) +=
          ((p[c1] - p[c]).squaredNorm() * cot2 + (p[c2] - p[c]).squaredNorm() * cot1) / 8.0;
    }
  }
  return A;
}

int ConnectedComponents(const MeshTopology& topo, std::vector<int>* component) {
  component->assign(topo.num_vertices, -1);
  int count = 0;
  std::vector<int> stack;
  for (int s = 0; s < topo.num_vertices; ++s) {
    if ((*component)[s] >= 0) continue;
    (*component)[s] = count;
    stack.push_back(s);
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      for (int k = topo.ring_offsets[i]; k < topo.ring_offsets[i + 1]; ++k) {
        const int j = topo.ring[k];
        if ((*component)[j] < 0) {
          (*component)[j] = count;
          stack.push_back(j);
        }
      }
    }
    ++count;
  }
  return count;
}

}  // namespace glass
