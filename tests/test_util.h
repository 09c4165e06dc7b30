// Helpers shared by the glass tests.
#pragma once

#include <string>

#include "common/mesh.h"

namespace glass::test {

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

// Writes `text` to `path` (test fixtures).
void WriteText(const std::string& path, const std::string& text);

}  // namespace glass::test
