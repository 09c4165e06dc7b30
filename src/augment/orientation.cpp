#include "augment/orientation.h"

#include "eval/metrics.h"
#include "solvers/rotation.h"

namespace glass {

MatrixX3d RotateOnto(const MatrixX3d& X, const MatrixX3d& target) {
  const Eigen::RowVector3d c = X.colwise().mean();
  const MatrixX3d Xc = X.rowwise() - c;
  const MatrixX3d Tc = target.rowwise() - target.colwise().mean();
  // S = Σ_v t_v x_vᵀ: OptimalRotation(S) minimises Σ_v ‖t_v − Q x_v‖².
  const Eigen::Matrix3d Q = OptimalRotation(Tc.transpose() * Xc);
  return (Xc * Q.transpose()).rowwise() + c;
}

Oriented OrientFarthest(const MatrixX3d& X, const std::vector<MatrixX3d>& landmarks,
                        const std::vector<MatrixX3d>& set_normalized) {
  std::vector<MatrixX3d> poses{X};
  for (const MatrixX3d& L : landmarks) poses.push_back(RotateOnto(X, L));
  std::vector<MatrixX3d> normalized = NormalizeEach(poses);
  const std::vector<double> d = NearestDistances(normalized, set_normalized);
  int k = 0;  // an empty set leaves every distance 0: X is kept
  for (int i = 1; i < static_cast<int>(d.size()); ++i)
    if (d[i] > d[k]) k = i;
  Oriented best;
  best.shape = std::move(poses[k]);
  best.normalized = std::move(normalized[k]);
  best.landmark = k - 1;
  best.distance = d[k];
  return best;
}

}  // namespace glass
