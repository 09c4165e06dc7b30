// The architecture and code-normalisation comparison of issue 4 (not a Google Benchmark: one
// training run per configuration). Trains on ../shared/data/horse-poses (decimated to 1000
// vertices) and evaluates on horse-gallop, the same mesh:
//   - reconstruction MSE of the training poses and of the 48 unseen gallop poses (encode→decode),
//     in unit-bounding-box-diagonal units;
//   - coverage of the gallop poses by 2000 samples z ~ N(0, s² I) (s = 1 and 0.1): mean over
//     gallop poses of the smallest mean per-vertex distance to a sample, each shape centred on its
//     bounding box and scaled to unit diagonal (the paper's supplement);
//   - mean relative ARAP energy of 200 samples to their nearest training pose;
//   - final batch-moment (Gaussian) loss and seconds per epoch.
//
//   build/bench/compare_architectures [EPOCHS=300] [SIGMA=1e-3]
#include <chrono>
#include <cstdio>
#include <string>

#include "io/dataset.h"
#include "resolution/decimate.h"
#include "solvers/arap_energy.h"
#include "vae/shape_vae.h"

using namespace glass;

namespace {

MatrixX3d UnitBox(const MatrixX3d& X) {
  const Eigen::RowVector3d lo = X.colwise().minCoeff(), hi = X.colwise().maxCoeff();
  return (X.rowwise() - 0.5 * (lo + hi)) / (hi - lo).norm();
}

double Coverage(const std::vector<MatrixX3d>& holdout, const std::vector<MatrixX3d>& generated) {
  std::vector<MatrixX3d> g;
  for (const MatrixX3d& X : generated) g.push_back(UnitBox(X));
  double sum = 0;
  for (const MatrixX3d& H : holdout) {
    const MatrixX3d h = UnitBox(H);
    double best = INFINITY;
    for (const MatrixX3d& X : g) best = std::min(best, (X - h).rowwise().norm().mean());
    sum += best;
  }
  return sum / holdout.size();
}

double Mse(const ShapeVae& m, const std::vector<MatrixX3d>& poses) {
  const std::vector<MatrixX3d> rec = m.DecodeNormalized(*m.Encode(poses));
  double s = 0;
  for (size_t p = 0; p < poses.size(); ++p)
    s += (rec[p] - m.normalization().Apply(poses[p])).squaredNorm() / poses[p].size();
  return s / poses.size();
}

}  // namespace

int main(int argc, char** argv) {
  const int epochs = argc > 1 ? std::atoi(argv[1]) : 300;
  const double sigma = argc > 2 ? std::atof(argv[2]) : 1e-3;
  const std::string root = std::string(GLASS_SOURCE_DIR) + "/../shared/data/";
  Result<Dataset> train = LoadDataset(root + "horse-poses"),
                  hold = LoadDataset(root + "horse-gallop");
  if (!train.ok() || !hold.ok()) {
    std::fprintf(stderr, "needs ../shared/data/horse-poses and horse-gallop\n");
    return 1;
  }
  DecimationOptions d;
  d.target_vertices = 1000;
  Result<Decimation> dec = DecimateKeepingVertices(train->mesh(0), d);
  std::vector<MatrixX3d> poses, gallop;
  for (const MatrixX3d& P : train->poses) poses.push_back(RestrictToSubset(P, dec->to_original));
  for (const MatrixX3d& P : hold->poses) gallop.push_back(RestrictToSubset(P, dec->to_original));
  const Normalization norm = *FitBoundingBox(poses);
  std::printf(
      "| encoder | codes | train MSE | gallop MSE | coverage s=1 | coverage s=0.1 | "
      "sample energy s=1 | Gaussian loss | s/epoch |\n|---|---|---|---|---|---|---|---|---|\n");
  for (int config = 0; config < 3; ++config) {
    VaeOptions o;
    o.architecture = config == 2 ? VaeArchitecture::kPointMlp : VaeArchitecture::kFlat;
    o.normalize_codes = config == 1;
    ShapeVae m = *ShapeVae::Create(o, dec->low.F, 1000, norm, 0);
    TrainOptions t;
    t.epochs = epochs;
    t.sigma = sigma;
    t.patience = 0;
    double gauss = 0;
    const auto start = std::chrono::steady_clock::now();
    Result<TrainSummary> r = m.Train(poses, t, [&](const EpochReport& e) {
      gauss = e.gaussian;
      return true;
    });
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().message().c_str());
      return 1;
    }
    const std::vector<MatrixX3d> s1 = m.Decode(m.SampleCodes(2000, 1, 1.0));
    const std::vector<MatrixX3d> s01 = m.Decode(m.SampleCodes(2000, 1, 0.1));
    double energy = 0;
    for (int i = 0; i < 200; ++i) {
      double best = INFINITY;
      for (const MatrixX3d& P : poses)
        best = std::min(best, ArapEnergy(P, dec->low.F).RelativeValue(s1[i]));
      energy += best / 200;
    }
    std::printf("| %s | %s | %.2e | %.2e | %.4f | %.4f | %.3e | %.3e | %.3f |\n",
                config == 2 ? "point-MLP" : "flat", o.normalize_codes ? "unit sphere" : "free",
                Mse(m, poses), Mse(m, gallop), Coverage(gallop, s1), Coverage(gallop, s01), energy,
                gauss, secs / epochs);
    std::fflush(stdout);
  }
  return 0;
}
