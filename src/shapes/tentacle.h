// glass's built-in default dataset: a tapered, capped tube (a "tentacle") with two joints, posed
// by joint rotations and linear blend skinning. Every user has it without data files; it is what
// `glass augment` runs on when no --data is given.
#pragma once

#include <string>
#include <vector>

#include "common/mesh.h"
#include "io/dataset.h"

namespace glass {

struct PoseSet {
  MatrixX3i F;                     // #F×3 faces shared by every pose
  std::vector<MatrixX3d> poses;    // each #V×3
  std::vector<std::string> names;  // one per pose, usable as file stems
};

// The tentacle: a closed surface along +z of length 12, radius tapering from 1 to 0.55, with
// `rings` rings of `per_ring` vertices plus two pole vertices; joints at z = 4 and z = 8 blended
// over ±1.5. Five poses: straight, curl, hook, s-bend, twist-bend (bends of 40° to 75° in
// different planes). Defaults give 786 vertices and 1568 faces.
PoseSet TentaclePoses(int rings = 49, int per_ring = 16);

// Poses between the landmarks, for measuring how a generated set fills the space between them:
// for every pair (a, b) of TentaclePoses' five (10 pairs) and t = k/(steps + 1), k = 1…steps,
// the tentacle skinned with each joint's rotation slerped from pose a's to pose b's by t.
// Named "<a>-<b>-<t>" (e.g. "curl-hook-0.50"); 10·steps poses, steps ≥ 1 (default 30 poses).
PoseSet TentacleBetweenPoses(int steps = 3, int rings = 49, int per_ring = 16);

// TentaclePoses as a Dataset, files named "builtin:tentacle/<pose name>".
Dataset TentacleDataset(int rings = 49, int per_ring = 16);
// TentacleBetweenPoses(3) as a Dataset, files named "builtin:tentacle-between/<pose name>".
Dataset TentacleBetweenDataset();

}  // namespace glass
