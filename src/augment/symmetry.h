// Mirror images of the landmarks (issue 14, session 24).
//
// The subjects of a shape collection are usually bilaterally symmetric (animals, people, faces):
// the mirror image of a pose, its left and right sides exchanged, is a pose of the same subject
// and exactly as plausible. The ARAP energy is blind to it (it depends only on edge geometry, and
// a reflection maps a pose and its rest alike), the paper's coverage is not, and the loop's latent
// steps never reach it: a cat curling to the left does not become one curling to the right. With
// augment.symmetry, each landmark's mirror image joins the landmarks before round 0.
//
// The mirror of a pose Z needs the template's symmetry map σ: for each vertex i, where its mirror
// partner lies. FindMirrorMap builds it on the most symmetric landmark X (the triangulation need
// not be symmetric, nor the pose exactly):
//   1. the reflection S (orthogonal, det −1, about X's centroid c) mapping X closest onto itself,
//      by iterative closest points from the three planes normal to X's principal axes;
//   2. the reflected copy B = c + (X − c)Sᵀ, and a copy Y of X fitted onto B's surface by ARAP
//      (ArapProjector's proximal problem ‖Y − T‖² + μE(Y | X) with T the closest points of Y on
//      B, re-found after each solve, μ rising): Y keeps X's edge geometry, so it is X's mirror
//      image with X's own triangles, even where the pose is not symmetric;
//   3. σ(i) = Y_i reflected back, c + (Y_i − c)S, near X's surface, in the frame of the closest
//      face of X: barycentric coordinates in the face's plane and an offset along its normal.
//      (Snapping σ(i) onto the surface instead folds triangles where several vertices snap onto
//      one edge: the mirror images then have degenerate faces.)
// Then Mirror(Z)_i = c_Z + (Z(σ(i)) − c_Z)Sᵀ, Z(σ(i)) the same frame on Z's face: Z's partner
// points reflected across S's plane through Z's centroid, and Mirror(X) = Y exactly. The
// landmarks share one world frame, so S is the subject's sagittal plane in every pose: a pose
// turned to the left has its mirror image turned to the right.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "common/enum_names.h"
#include "common/mesh.h"
#include "common/status.h"

namespace glass {

// Whether the subject is mirror symmetric is the user's knowledge, not the mesh's: a posed
// animal is far from symmetric as a point set and a lopsided blob can be mapped onto its
// reflection almost isometrically (tests), so no threshold on the map decides it.
enum class SymmetryMode {
  kNone,    // the landmarks as given (the paper)
  kMirror,  // and each landmark's mirror image, as one more landmark
};

inline const EnumNames<SymmetryMode>& SymmetryModeNames() {
  static const EnumNames<SymmetryMode> names = {{"none", SymmetryMode::kNone},
                                                {"mirror", SymmetryMode::kMirror}};
  return names;
}

struct MirrorMapOptions {
  int icp_iterations = 30;         // closest-point iterations of the reflection, per start plane
  int icp_samples = 2000;          // query vertices of the reflection's ICP (an even subsample)
  int fit_iterations = 8;          // closest-point updates of the ARAP fit per weight μ
  int fit_solver_iterations = 20;  // local-global iterations per update (warm-started)
  // The fit's weights μ of E(Y | X) against ‖Y − T‖², per 1000 vertices (μ = w·#V/1000; both
  // terms are squared lengths): from a close attachment to the reflected surface to a stiffer,
  // more isometric copy.
  std::vector<double> fit_weights = {0.3, 1.0, 3.0};
};

struct MirrorMap {
  int reference = 0;             // the pose the map was built on (the most symmetric)
  Eigen::Matrix3d reflection;    // S: orthogonal, det −1, acting on centred row vectors (x Sᵀ)
  std::vector<int> face;         // #V: the face whose frame holds vertex i's mirror partner σ(i)
  Eigen::MatrixX3d barycentric;  // #V×3: σ(i)'s foot in face[i]'s plane (summing to 1; slightly
                                 // outside [0, 1] where σ(i) lies beyond the face)
  Eigen::VectorXd offset;        // #V: σ(i)'s distance from that plane along the unit normal
  double reflection_residual = 0;  // mean distance of the reflected reference to itself ÷ its
                                   // bounding-box diagonal (ICP, step 1)
  double fit_residual = 0;         // mean distance of the fitted copy Y to B's surface ÷ diagonal
  double edge_change = 0;          // median |ℓ′/ℓ − 1| over the edges of Mirror(reference)
  // (the map's departure from an isometry; 0 for an exact symmetry)
  double seconds = 0;  // FindMirrorMap's wall time
};

// The symmetry map of poses (each #V×3, one triangulation F #F×3) built on the pose whose
// reflection residual is smallest. Fails on fewer than 4 vertices, a pose without faces, or a
// solver failure, naming it.
Result<MirrorMap> FindMirrorMap(const std::vector<MatrixX3d>& poses, const MatrixX3i& F,
                                const MirrorMapOptions& options = {});

// The mirror image of Z (#V×3, triangulation F): Z's partner points σ(i) (each face's frame
// on Z: its corners' barycentric blend plus the offset along its unit normal) reflected by the
// map's S across the plane through Z's centroid.
MatrixX3d Mirror(const MatrixX3d& Z, const MatrixX3i& F, const MirrorMap& map);

// The point of triangle (a, b, c) closest to p (Ericson's region test: exact on faces, edges and
// corners): its barycentric coordinates (summing to 1, each in [0, 1]) and position.
struct SurfacePoint {
  int face = -1;  // set by surface searches; −1 for a lone triangle
  Eigen::Vector3d barycentric = Eigen::Vector3d::Zero();
  Eigen::RowVector3d point = Eigen::RowVector3d::Zero();
};
SurfacePoint ClosestPointOnTriangle(const Eigen::RowVector3d& p, const Eigen::RowVector3d& a,
                                    const Eigen::RowVector3d& b, const Eigen::RowVector3d& c);

}  // namespace glass
