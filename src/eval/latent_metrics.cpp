#include "eval/latent_metrics.h"

#include "eval/metrics.h"
#include "solvers/arap_energy.h"

namespace glass {

namespace {

Status CheckPoses(const ShapeVae& model, const std::vector<MatrixX3d>& poses, const char* what) {
  for (size_t i = 0; i < poses.size(); ++i)
    if (poses[i].rows() != model.num_vertices())
      return InvalidArgument(std::string(what) + " " + std::to_string(i) + " has " +
                             std::to_string(poses[i].rows()) + " vertices, the model " +
                             std::to_string(model.num_vertices()));
  return Status::Ok();
}

// Decodes a + t_k (b − a) for t_k = t0 + (t1 − t0) k / steps, k = 0..steps, in batches.
std::vector<MatrixX3d> DecodePath(const ShapeVae& model, const Eigen::VectorXd& a,
                                  const Eigen::VectorXd& b, double t0, double t1, int steps) {
  std::vector<MatrixX3d> out;
  constexpr int kBatch = 128;
  for (int start = 0; start <= steps; start += kBatch) {
    const int n = std::min(kBatch, steps + 1 - start);
    Eigen::MatrixXd Z(n, a.size());
    for (int k = 0; k < n; ++k) {
      const double t = t0 + (t1 - t0) * (start + k) / steps;
      Z.row(k) = (a + t * (b - a)).transpose();
    }
    for (MatrixX3d& X : model.Decode(Z)) out.push_back(std::move(X));
  }
  return out;
}

}  // namespace

Result<std::vector<double>> LandmarkReconstruction(const ShapeVae& model,
                                                   const std::vector<MatrixX3d>& landmarks) {
  Result<std::vector<double>> r = model.ReconstructionErrors(landmarks);
  if (!r.ok()) return Status(r.status().code(), "landmark reconstruction: " + r.status().message());
  return r;
}

Result<InterpolationMetrics> InterpolationScores(const ShapeVae& model,
                                                 const std::vector<MatrixX3d>& landmarks,
                                                 const InterpolationOptions& o) {
  if (landmarks.size() < 2) return InvalidArgument("interpolation needs at least two landmarks");
  if (o.dense_steps < 1 || o.frames < 2)
    return InvalidArgument("interpolation: dense_steps ≥ 1 and frames ≥ 2");
  GLASS_RETURN_IF_ERROR(CheckPoses(model, landmarks, "landmark"));
  Result<Eigen::MatrixXd> Z = model.Encode(landmarks);
  if (!Z.ok()) return Z.status();
  std::vector<ArapEnergy> energy;
  for (const MatrixX3d& L : landmarks) energy.emplace_back(L, model.faces());
  InterpolationMetrics m;
  int paths = 0, frames = 0;
  for (size_t i = 0; i < landmarks.size(); ++i)
    for (size_t j = i + 1; j < landmarks.size(); ++j) {
      const Eigen::VectorXd a = Z->row(i).transpose(), b = Z->row(j).transpose();
      std::vector<std::vector<MatrixX3d>> segments;
      if (o.extrapolate) {
        segments.push_back(DecodePath(model, a, b, 1.0, 2.0, o.dense_steps));
        segments.push_back(DecodePath(model, a, b, 0.0, -1.0, o.dense_steps));
      } else {
        segments.push_back(DecodePath(model, a, b, 0.0, 1.0, o.dense_steps));
      }
      for (const std::vector<MatrixX3d>& dense : segments) {
        const std::vector<MatrixX3d> kept = ResampleByArcLength(dense, o.frames);
        m.frame_std += ConsecutiveDistanceStd(NormalizeEach(kept));
        m.smoothness += MeanMeshSmoothness(kept, model.faces(), o.smoothness_scale);
        for (const MatrixX3d& f : kept) {
          m.arap += 0.5 * (energy[i].RelativeValue(f) + energy[j].RelativeValue(f));
          ++frames;
        }
        ++paths;
      }
      ++m.pairs;
    }
  m.frame_std /= paths;
  m.smoothness /= paths;
  m.arap /= frames;
  return m;
}

Result<SequenceMetrics> SequenceScores(const ShapeVae& model,
                                       const std::vector<MatrixX3d>& sequence,
                                       const std::vector<int>& keyframes) {
  if (keyframes.size() < 2) return InvalidArgument("sequence metrics need at least two keyframes");
  for (size_t k = 0; k < keyframes.size(); ++k)
    if (keyframes[k] < 0 || keyframes[k] >= static_cast<int>(sequence.size()) ||
        (k > 0 && keyframes[k] <= keyframes[k - 1]))
      return InvalidArgument("keyframes must be ascending indices into the " +
                             std::to_string(sequence.size()) + " frames");
  GLASS_RETURN_IF_ERROR(CheckPoses(model, sequence, "frame"));
  Result<Eigen::MatrixXd> Z = model.Encode(sequence);
  if (!Z.ok()) return Z.status();
  SequenceMetrics m;
  auto relative_error = [](const MatrixX3d& X, const MatrixX3d& truth) {
    const double diag = BoundingBoxDiagonal(truth);
    return MeanVertexDistance(X, truth) / diag;
  };
  for (size_t k = 0; k + 1 < keyframes.size(); ++k) {
    const int k0 = keyframes[k], k1 = keyframes[k + 1];
    for (int t = k0 + 1; t < k1; ++t) {
      const double s = static_cast<double>(t - k0) / (k1 - k0);
      const Eigen::MatrixXd z = ((1 - s) * Z->row(k0) + s * Z->row(k1));
      m.interpolation_error += relative_error(model.Decode(z)[0], sequence[t]);
      m.reconstruction_error += relative_error(model.Decode(Z->row(t))[0], sequence[t]);
      ++m.excluded;
    }
  }
  if (m.excluded == 0) return InvalidArgument("no frames lie between the keyframes");
  m.interpolation_error /= m.excluded;
  m.reconstruction_error /= m.excluded;
  return m;
}

}  // namespace glass
