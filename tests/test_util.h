// Helpers shared by the glass tests.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "common/mesh.h"
#include "shapes/primitives.h"

namespace glass::test {

// The unit square (0,0) (1,0) (1,1) (0,1) split along (0, 2) into faces (0,1,2), (0,2,3): right
// angles opposite the diagonal.
Mesh UnitSquare();

// A fresh empty folder under the system temp dir, unique per call.
std::string TempDir();

// Path of a mesh from libcgal-demo's data.tar.gz (e.g. "elephant.off"), extracted once into a
// temp folder. Fails the calling test if the package is missing (scripts/install-deps.sh installs
// it), so tests on real meshes never silently pass.
std::string CgalMesh(const std::string& name);

// ../shared/data beside the checkout, or "" where it is absent (tests on it skip only then).
std::string SharedDataDir();

// V with every coordinate moved by scale·N(0, 1), seeded.
MatrixX3d Perturb(const MatrixX3d& V, double scale, unsigned seed);

// A uniformly random rotation (a normalised Gaussian quaternion) drawn from rng.
Eigen::Matrix3d RandomRotation(std::mt19937& rng);

// The quarter turn about +z (x → y): it permutes the bounding box's extents, so it keeps the box's
// diagonal and commutes with the metrics' per-shape normalisation.
Eigen::Matrix3d QuarterTurnZ();

// Writes `text` to `path` (test fixtures).
void WriteText(const std::string& path, const std::string& text);

// A smaller bent tube for fast solver tests: TubeMesh(24, 16, 1, 6) with ring 0 fixed and
// ring 23 rotated by 60° about +y through (0, 0, 3); constraints in the order ring 0, ring 23
// interleaved per vertex of the ring.
DeformationProblem SmallBendProblem();

// A tube (rings × per_ring vertices, radius 1, length 4) bent about +y through its middle by each
// angle (radians): an articulated pose family for training tests that must run anywhere.
std::vector<MatrixX3d> BentTubePoses(const std::vector<double>& angles, int rings, int per_ring,
                                     MatrixX3i* F);

// Runs the glass binary with `args` (a shell command line fragment); stdout and stderr together.
struct CliRun {
  int code;
  std::string output;
};
CliRun RunGlass(const std::string& args);
// As RunGlass with the streams apart: `output` is stdout only, *err receives stderr.
CliRun RunGlassSplit(const std::string& args, std::string* err);
// The CLI tests' data: a folder (test::TempDir()) with the 5 generated tentacle poses (9 rings × 8,
// 74 vertices) in poses/ and `config_json` in tiny.json.
struct TentacleFixture {
  std::string dir, data, config;
};
TentacleFixture MakeTentacleFixture(const std::string& config_json);

// Runs a shell command line; stdout and stderr together.
CliRun RunShell(const std::string& command);

}  // namespace glass::test
