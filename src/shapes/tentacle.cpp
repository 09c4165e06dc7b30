#include "shapes/tentacle.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "shapes/primitives.h"

namespace glass {

namespace {

constexpr double kLength = 12.0;
constexpr double kJoints[2] = {4.0, 8.0};
constexpr double kBlend = 1.5;  // half-width of the skinning blend around each joint

double SmoothStep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

struct JointPose {
  Eigen::Vector3d axis;  // rotation axis (normalised here)
  double degrees;
};

// The five landmark poses: two joint rotations each.
struct NamedPose {
  const char* name;
  JointPose joints[2];
};
const JointPose kStill{Eigen::Vector3d::UnitX(), 0.0};
const NamedPose kPoses[] = {
    {"straight", {kStill, kStill}},
    {"curl", {{Eigen::Vector3d::UnitY(), 50}, {Eigen::Vector3d::UnitY(), 55}}},
    {"hook", {{Eigen::Vector3d::UnitX(), -60}, {Eigen::Vector3d::UnitX(), -20}}},
    {"s-bend", {{Eigen::Vector3d::UnitY(), 45}, {Eigen::Vector3d::UnitY(), -75}}},
    {"twist-bend", {{Eigen::Vector3d::UnitX(), 40}, {Eigen::Vector3d(1, 1, 0), 70}}},
};
constexpr int kPoseCount = sizeof(kPoses) / sizeof(kPoses[0]);

Eigen::AngleAxisd Rotation(const JointPose& j) {
  return Eigen::AngleAxisd(j.degrees * M_PI / 180.0, j.axis.normalized());
}

// Linear blend skinning of `rest` with bone k rotated by joints 0..k−1 composed (each about its
// joint centre on the rest axis).
MatrixX3d Skin(const MatrixX3d& rest, const Eigen::Matrix3d (&joints)[2]) {
  Eigen::Isometry3d bone[3];
  bone[0].setIdentity();
  for (int j = 0; j < 2; ++j) {
    const Eigen::Vector3d c(0.0, 0.0, kJoints[j]);
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.translate(c).rotate(joints[j]).translate(-c);
    bone[j + 1] = bone[j] * local;
  }
  MatrixX3d X(rest.rows(), 3);
  for (Eigen::Index i = 0; i < rest.rows(); ++i) {
    const Eigen::Vector3d p = rest.row(i).transpose();
    const double t0 = SmoothStep((p.z() - kJoints[0] + kBlend) / (2 * kBlend));
    const double t1 = SmoothStep((p.z() - kJoints[1] + kBlend) / (2 * kBlend));
    const double w[3] = {1.0 - t0, t0 * (1.0 - t1), t0 * t1};
    Eigen::Vector3d q = Eigen::Vector3d::Zero();
    for (int b = 0; b < 3; ++b) q += w[b] * (bone[b] * p);
    X.row(i) = q.transpose();
  }
  return X;
}

// The rest mesh (straight, tapered, capped) as a PoseSet with no poses.
PoseSet RestTentacle(int rings, int per_ring, MatrixX3d* rest_out) {
  const Mesh tube = TubeMesh(rings, per_ring, 1.0, kLength);
  const int n = static_cast<int>(tube.V.rows());
  MatrixX3d rest(n + 2, 3);
  rest.topRows(n) = tube.V;
  for (int i = 0; i < n; ++i) {
    const double taper = 1.0 - 0.45 * tube.V(i, 2) / kLength;
    rest(i, 0) *= taper;
    rest(i, 1) *= taper;
  }
  const double ring_step = kLength / (rings - 1);
  rest.row(n) << 0.0, 0.0, -0.5 * ring_step;               // bottom pole
  rest.row(n + 1) << 0.0, 0.0, kLength + 0.5 * ring_step;  // top pole
  PoseSet set;
  set.F.resize(tube.F.rows() + 2 * per_ring, 3);
  set.F.topRows(tube.F.rows()) = tube.F;
  Eigen::Index f = tube.F.rows();
  const int top = (rings - 1) * per_ring;
  for (int j = 0; j < per_ring; ++j) {
    const int j1 = (j + 1) % per_ring;
    set.F.row(f++) << n, j1, j;                  // faces −z: ring 0 runs counter-clockwise
    set.F.row(f++) << n + 1, top + j, top + j1;  // faces +z
  }
  *rest_out = rest;
  return set;
}

}  // namespace

PoseSet TentaclePoses(int rings, int per_ring) {
  MatrixX3d rest;
  PoseSet set = RestTentacle(rings, per_ring, &rest);
  for (const NamedPose& p : kPoses) {
    const Eigen::Matrix3d q[2] = {Rotation(p.joints[0]).toRotationMatrix(),
                                  Rotation(p.joints[1]).toRotationMatrix()};
    set.poses.push_back(Skin(rest, q));
    set.names.push_back(p.name);
  }
  return set;
}

PoseSet TentacleBetweenPoses(int steps, int rings, int per_ring) {
  MatrixX3d rest;
  PoseSet set = RestTentacle(rings, per_ring, &rest);
  for (int a = 0; a < kPoseCount; ++a)
    for (int b = a + 1; b < kPoseCount; ++b)
      for (int k = 1; k <= steps; ++k) {
        const double t = static_cast<double>(k) / (steps + 1);
        Eigen::Matrix3d q[2];
        for (int j = 0; j < 2; ++j)
          q[j] = Eigen::Quaterniond(Rotation(kPoses[a].joints[j]))
                     .slerp(t, Eigen::Quaterniond(Rotation(kPoses[b].joints[j])))
                     .toRotationMatrix();
        set.poses.push_back(Skin(rest, q));
        char name[96];
        std::snprintf(name, sizeof name, "%s-%s-%.2f", kPoses[a].name, kPoses[b].name, t);
        set.names.push_back(name);
      }
  return set;
}

namespace {
Dataset AsDataset(const PoseSet& set, const std::string& prefix) {
  Dataset d;
  d.F = set.F;
  d.poses = set.poses;
  for (const std::string& n : set.names) d.files.push_back(prefix + n);
  return d;
}
}  // namespace

Dataset TentacleDataset(int rings, int per_ring) {
  return AsDataset(TentaclePoses(rings, per_ring), "builtin:tentacle/");
}

Dataset TentacleBetweenDataset() {
  return AsDataset(TentacleBetweenPoses(), "builtin:tentacle-between/");
}

}  // namespace glass
