#include "shapes/primitives.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

namespace glass {

Mesh GridMesh(int nx, int ny, double width, double height) {
  Mesh m;
  m.V.resize((nx + 1) * (ny + 1), 3);
  for (int y = 0; y <= ny; ++y)
    for (int x = 0; x <= nx; ++x) m.V.row(y * (nx + 1) + x) << width * x / nx, height * y / ny, 0.0;
  m.F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) {
      const int a = y * (nx + 1) + x, b = a + 1, c = a + nx + 1, d = c + 1;
      if ((x + y) % 2 == 0) {
        m.F.row(f++) << a, b, d;
        m.F.row(f++) << a, d, c;
      } else {
        m.F.row(f++) << a, b, c;
        m.F.row(f++) << b, d, c;
      }
    }
  return m;
}

Mesh EggMesh(int n, double bend, double turn, double taper) {
  Mesh m = CubeSphereMesh(n);
  const double a = turn * M_PI / 180.0, ca = std::cos(a), sa = std::sin(a);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double sx = m.V(i, 0), sy = ca * m.V(i, 1) - sa * m.V(i, 2),
                 sz = sa * m.V(i, 1) + ca * m.V(i, 2);
    const double w = 1.0 + taper * sx, z = 0.6 * w * sz, x = 2.0 * sx + 0.3 * z, y = w * sy;
    const double t = std::clamp((x + 1.0) / 2.0, 0.0, 1.0);
    const double angle = bend * t * t * (3 - 2 * t), c = std::cos(angle), s = std::sin(angle);
    m.V.row(i) << c * x - s * y, s * x + c * y, z;
  }
  return m;
}

Mesh CubeSphereMesh(int n, double radius) {
  std::map<std::tuple<int, int, int>, int> index;
  std::vector<Eigen::Vector3d> points;
  auto vertex = [&](int x, int y, int z) {
    const auto key = std::make_tuple(x, y, z);
    auto it = index.find(key);
    if (it != index.end()) return it->second;
    const int id = static_cast<int>(points.size());
    index.emplace(key, id);
    // Equal-angle warp of the cube coordinates spreads vertices more evenly than plain projection.
    Eigen::Vector3d p(x, y, z);
    p = (p / n).array() * 2.0 - 1.0;
    for (int c = 0; c < 3; ++c) p(c) = std::tan(p(c) * M_PI / 4.0);
    points.push_back(radius * p.normalized());
    return id;
  };
  std::vector<Eigen::Vector3i> faces;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      // In-plane axes u, v with e_u × e_v = ±e_axis, so triangles face outward.
      int u = (axis + 1) % 3, v = (axis + 2) % 3;
      if (side == 0) std::swap(u, v);
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          int ids[2][2];
          for (int da = 0; da < 2; ++da)
            for (int db = 0; db < 2; ++db) {
              int c[3];
              c[axis] = side * n;
              c[u] = a + da;
              c[v] = b + db;
              ids[da][db] = vertex(c[0], c[1], c[2]);
            }
          if ((a + b) % 2 == 0) {
            faces.emplace_back(ids[0][0], ids[1][0], ids[1][1]);
            faces.emplace_back(ids[0][0], ids[1][1], ids[0][1]);
          } else {
            faces.emplace_back(ids[0][0], ids[1][0], ids[0][1]);
            faces.emplace_back(ids[1][0], ids[1][1], ids[0][1]);
          }
        }
    }
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) m.V.row(i) = points[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t f = 0; f < faces.size(); ++f) m.F.row(f) = faces[f].transpose();
  return m;
}

Mesh TubeMesh(int rings, int per_ring, double radius, double length) {
  Mesh m;
  m.V.resize(rings * per_ring, 3);
  for (int k = 0; k < rings; ++k)
    for (int j = 0; j < per_ring; ++j) {
      const double angle = 2.0 * M_PI * (j + 0.5 * (k % 2)) / per_ring;
      m.V.row(k * per_ring + j) << radius * std::cos(angle), radius * std::sin(angle),
          length * k / (rings - 1);
    }
  m.F.resize(2 * (rings - 1) * per_ring, 3);
  int f = 0;
  for (int k = 0; k + 1 < rings; ++k)
    for (int j = 0; j < per_ring; ++j) {
      const int j1 = (j + 1) % per_ring;
      const int a = k * per_ring + j, b = k * per_ring + j1;
      const int c = (k + 1) * per_ring + j, d = (k + 1) * per_ring + j1;
      if (k % 2 == 0) {
        // Upper ring is shifted by +½: c sits between a and b.
        m.F.row(f++) << a, b, c;
        m.F.row(f++) << c, b, d;
      } else {
        // Lower ring is shifted: b sits between c and d.
        m.F.row(f++) << a, d, c;
        m.F.row(f++) << a, b, d;
      }
    }
  return m;
}

namespace {
DeformationProblem Finish(std::string name, Mesh mesh, std::vector<int> fixed, MatrixX3d targets) {
  DeformationProblem p{std::move(name), std::move(mesh), std::move(fixed), std::move(targets), {}};
  p.initial = p.mesh.V;
  for (size_t k = 0; k < p.fixed.size(); ++k) p.initial.row(p.fixed[k]) = p.targets.row(k);
  return p;
}
}  // namespace

DeformationProblem BentTubeProblem() {
  const int rings = 110, per_ring = 64;
  Mesh mesh = TubeMesh(rings, per_ring, 1.0, 10.0);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 3.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::RowVector3d center(0.0, 0.0, 5.0);
  std::vector<int> fixed;
  MatrixX3d targets(2 * per_ring, 3);
  for (int j = 0; j < per_ring; ++j) {
    fixed.push_back(j);
    targets.row(j) = mesh.V.row(j);
  }
  for (int j = 0; j < per_ring; ++j) {
    const int v = (rings - 1) * per_ring + j;
    fixed.push_back(v);
    targets.row(per_ring + j) = (mesh.V.row(v) - center) * R.transpose() + center;
  }
  return Finish("bent-tube", std::move(mesh), std::move(fixed), std::move(targets));
}

DeformationProblem SphereCapProblem(int n) {
  Mesh mesh = CubeSphereMesh(n, 1.0);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<int> fixed;
  std::vector<Eigen::RowVector3d> t;
  for (int i = 0; i < mesh.V.rows(); ++i) {
    const double z = mesh.V(i, 2);
    if (z > 0.8) {
      fixed.push_back(i);
      t.push_back(mesh.V.row(i));
    } else if (z < -0.8) {
      fixed.push_back(i);
      t.push_back(mesh.V.row(i) * R.transpose() + Eigen::RowVector3d(0, 0, -0.25));
    }
  }
  MatrixX3d targets(static_cast<Eigen::Index>(t.size()), 3);
  for (size_t k = 0; k < t.size(); ++k) targets.row(k) = t[k];
  std::string name = "sphere-" + std::to_string(mesh.V.rows());
  return Finish(std::move(name), std::move(mesh), std::move(fixed), std::move(targets));
}

}  // namespace glass
