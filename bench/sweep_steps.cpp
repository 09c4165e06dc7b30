// The step-size sweep behind the README's choice of δ, candidates and max_step_energy: for each
// setting, ExploreSeed on every shape of DATA (at most 10, evenly picked) with 4 generator seeds
// each, against MODEL; prints acceptance, mean α, mean E_rel before projection and the mean vertex
// move of accepted shapes over the bounding-box diagonal.
//
//   build/bench/sweep_steps MODEL DATA [MAX_STEP_ENERGY (default 0: the paper's rule alone)]
#include <cstdio>
#include <cstdlib>

#include "augment/explore.h"
#include "io/dataset.h"
#include "vae/shape_vae.h"

int main(int argc, char** argv) {
  using namespace glass;
  if (argc < 3) {
    std::fprintf(stderr, "usage: sweep_steps MODEL DATA [MAX_STEP_ENERGY]\n");
    return 2;
  }
  Result<ShapeVae> vae = ShapeVae::Load(argv[1]);
  Result<Dataset> data = LoadDataset(argv[2]);
  if (!vae.ok() || !data.ok()) {
    std::fprintf(stderr, "%s\n", (!vae.ok() ? vae.status() : data.status()).message().c_str());
    return 1;
  }
  SetVaeInferenceThreads();
  const double max_step_energy = argc > 3 ? std::atof(argv[3]) : 0.0;
  CosineSet set(data->num_vertices());
  for (const MatrixX3d& P : data->poses) set.Add(vae->normalization().Apply(P));
  const int stride = std::max(1, data->num_poses() / 10);
  for (CandidateMode mode : {CandidateMode::kResidual, CandidateMode::kDecoded})
    for (double delta : {1e-3, 1e-5, 5e-6, 3e-6, 1e-6}) {
      AugmentOptions o;
      o.delta = delta;
      o.candidates = mode;
      o.max_step_energy = max_step_energy;
      int accepted = 0, n = 0;
      double alpha = 0, before = 0, move = 0;
      for (int i = 0; i < data->num_poses(); i += stride)
        for (int r = 0; r < 4; ++r) {
          const MatrixX3d& W = data->poses[i];
          const SeedResult s = ExploreSeed(*vae, W, set, o, MixSeed(7, i, r));
          ++n;
          alpha += s.alpha;
          before += s.energy_before;
          if (!s.accepted) continue;
          ++accepted;
          const double diag = BoundingBoxDiagonal(W);
          move += (s.shape - W).rowwise().norm().mean() / diag;
        }
      std::printf("%-8s delta %.0e  accepted %3d/%d  alpha %.3f  E_before %.2e  move/diag %.2e\n",
                  mode == CandidateMode::kResidual ? "residual" : "decoded", delta, accepted, n,
                  alpha / n, before / n, accepted ? move / accepted : 0.0);
    }
  return 0;
}
