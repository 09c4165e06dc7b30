// Generated meshes and deformation problems for tests, benchmarks and demos (no data files).
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"

namespace glass {

// Planar (nx+1)×(ny+1) grid in z = 0 over [0, width]×[0, height], two triangles per cell,
// alternating diagonals; counter-clockwise seen from +z.
Mesh GridMesh(int nx, int ny, double width = 1.0, double height = 1.0);

// Closed sphere of radius r from a cube subdivided n×n per face and projected onto the sphere:
// 6n² + 2 vertices, valence 3 to 6, outward-oriented. n = 16, 34, 65, 129 give about 1.5k, 7k,
// 25k and 100k vertices.
Mesh CubeSphereMesh(int n, double radius = 1.0);

// A mirror-symmetric egg with a known mirror image for every pose (the mirror-image tests and
// bench/sweep_mirror). On CubeSphereMesh(n) turned by `turn` degrees about x (0: a vertex set
// symmetric under y → −y, whose triangle diagonals are not; otherwise no symmetric vertex set),
// the point s maps to (2 s_x + 0.3 z, w s_y, 0.6 w s_z), z = 0.6 w s_z, w = 1 + taper·s_x: an
// egg 4 × 2 × 1.2 sheared in x–z, wider at +x by the taper, whose one mirror plane is y = 0. Its
// front is then turned by `bend` radians about the z axis, gradually over −1 ≤ x ≤ 1 (each point
// by bend·smoothstep((x + 1)/2), x before the turn): a near-isometric pose without the mirror
// plane, whose mirror image is the egg bent by −bend.
Mesh EggMesh(int n, double bend = 0.0, double turn = 0.0, double taper = 0.0);

// Open tube along +z: `rings` rings of `per_ring` vertices, radius r, length `length`; ring k at
// z = length·k/(rings−1), vertex j of ring k at angle 2π(j + ½(k mod 2))/per_ring. Vertex index
// k·per_ring + j. Outward-oriented.
Mesh TubeMesh(int rings = 110, int per_ring = 64, double radius = 1.0, double length = 10.0);

// A constrained deformation: move `fixed` vertices to `targets` (#fixed×3) and find the rest.
struct DeformationProblem {
  std::string name;
  Mesh mesh;               // rest mesh
  std::vector<int> fixed;  // constrained vertex indices
  MatrixX3d targets;       // #fixed×3 their prescribed positions
  MatrixX3d initial;       // #V×3 initial guess: rest positions with the targets substituted
};

// The bent tube: TubeMesh() with ring 0 fixed in place and ring 109 rotated by 60° about the +y
// axis through (0, 0, 5).
DeformationProblem BentTubeProblem();

// CubeSphereMesh(n) with the cap z > 0.8 fixed and the cap z < −0.8 twisted by 90° about the
// z axis and pulled down by 0.25.
DeformationProblem SphereCapProblem(int n);

}  // namespace glass
