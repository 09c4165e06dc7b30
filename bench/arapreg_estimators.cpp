// Bias, variance and cost of the estimators of ARAPReg's trace penalty against the exact one on
// real poses (issue 13): the README's estimator table. A flat VAE (the defaults, K = 32) is
// trained for EPOCHS epochs (default 10) on 1000 seeded blends of horse-poses 1–10 decimated to
// 1000 vertices, with the exact penalty; then, for one batch of 16 training codes drawn as
// training draws them (z = μ + σ ε), each estimator is evaluated DRAWS times (default 400):
//   exact-16   tr(H̄) on all 16 codes: the reference value T and decoder gradient g;
//   subset-4   exact on 4 random codes of the 16 (train.energy_samples = 4, the former default);
//   probes-P   ArapRegProbeLoss with P orthonormal probes on all 16 (train.energy_probes = P).
// Columns: relative bias (mean − T)/T with two standard errors, relative standard deviation of
// one draw, the gradient's relative RMS error sqrt(E‖ĝ − g‖²)/‖g‖ and mean cosine to g, and the
// time of one forward + backward (1 thread).
//
//   build/bench/arapreg_estimators [EPOCHS] [DRAWS]     (needs ../shared/data/horse-poses)
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "bench_data.h"
#include "bench_torch.h"
#include "io/normalization.h"
#include "vae/losses.h"
#include "vae/model.h"
#include "vae/trainer.h"

namespace glass {
namespace {

torch::Tensor FlatGrad(Vae& vae) {
  std::vector<torch::Tensor> g;
  for (const auto& p : vae->parameters())
    g.push_back(p.grad().defined() ? p.grad().reshape({-1}).clone()
                                   : torch::zeros({p.numel()}, p.options()));
  return torch::cat(g).to(torch::kDouble);
}

int Main(int argc, char** argv) {
  const int epochs = argc > 1 ? std::atoi(argv[1]) : 10;
  const int draws = argc > 2 ? std::atoi(argv[2]) : 400;
  std::optional<BenchPoses> h = HorsePoses(10, 1000);
  if (!h) {
    std::fprintf(stderr, "arapreg_estimators: ../shared/data/horse-poses is not present\n");
    return 1;
  }
  const std::vector<MatrixX3d> poses = Blends(h->poses, 1000, 3);
  const Normalization norm = *FitBoundingBox(poses);
  const int64_t n = poses[0].rows();
  const torch::Tensor shapes = NormalizedShapes(poses, norm);
  SetTorchThreads(1, 1);
  torch::manual_seed(1);
  VaeOptions vo;
  vo.num_vertices = n;
  Vae vae(vo);
  TrainOptions t;
  t.epochs = epochs;
  t.energy_probes = 0;
  t.energy_samples = 4;
  t.threads = 1;
  std::printf("training %d epochs on 1000 horse blends (N = %lld, exact penalty)...\n", epochs,
              static_cast<long long>(n));
  std::fflush(stdout);
  if (Result<TrainSummary> s = TrainVae(vae, shapes, h->F, t); !s.ok()) {
    std::fprintf(stderr, "%s\n", s.status().message().c_str());
    return 1;
  }
  vae->train();
  const TorchArapHessian hessian(h->F, static_cast<int>(n), WeightType::kCotangentClamped, 1e-6);
  torch::manual_seed(2);
  const torch::Tensor x = shapes.index_select(0, torch::randperm(1000).narrow(0, 0, 16));
  torch::Tensor z;
  {
    torch::NoGradGuard g;
    const VaeEncoding e = vae->Encode(x);
    z = e.mean + torch::exp(e.log_std.clamp(-20.0, 5.0)) * torch::randn_like(e.mean);
  }
  auto exact_on = [&](const torch::Tensor& zs) {
    return ArapRegLoss(*vae, hessian, zs, EnergyPenalty::kTrace, 1.0);
  };
  vae->zero_grad();
  torch::Tensor T = exact_on(z);
  T.backward();
  const double Tv = T.item<double>();
  const torch::Tensor g = FlatGrad(vae);
  const double gnorm = g.norm().item<double>();
  std::printf("exact penalty on 16 codes: %.6g, |gradient| %.4g, %d draws per estimator\n\n", Tv,
              gnorm, draws);
  std::printf(
      "| estimator | columns per batch | rel. bias (± 2 s.e.) | rel. std of one draw | "
      "gradient rel. RMS error | gradient cosine | forward + backward (1 thread) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  struct Est {
    std::string name;
    int columns;
    std::function<torch::Tensor()> eval;
  };
  std::mt19937 subset_rng(5);
  std::vector<Est> ests;
  ests.push_back({"exact, 16 codes", 16 * 32, [&] { return exact_on(z); }});
  ests.push_back({"exact, 4 random codes of 16 (former default)", 4 * 32, [&] {
                    std::vector<int64_t> idx(16);
                    std::iota(idx.begin(), idx.end(), 0);
                    std::shuffle(idx.begin(), idx.end(), subset_rng);
                    idx.resize(4);
                    return exact_on(z.index_select(0, torch::tensor(idx)));
                  }});
  for (int P : {1, 2, 4, 8})
    ests.push_back({std::to_string(P) + " probe(s), 16 codes", 16 * P,
                    [&, P] { return ArapRegProbeLoss(*vae, hessian, z, P); }});
  for (const Est& e : ests) {
    double sum = 0, sum2 = 0, gerr = 0, cos = 0, secs = 0;
    for (int d = 0; d < draws; ++d) {
      vae->zero_grad();
      const auto t0 = std::chrono::steady_clock::now();
      const torch::Tensor v = e.eval();
      v.backward();
      secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double vv = v.item<double>();
      sum += vv;
      sum2 += vv * vv;
      const torch::Tensor gh = FlatGrad(vae);
      gerr += (gh - g).pow(2).sum().item<double>();
      cos += (gh.dot(g) / (gh.norm() * gnorm)).item<double>();
    }
    const double mean = sum / draws, var = std::max(0.0, sum2 / draws - mean * mean);
    const double sd = std::sqrt(var);
    std::printf("| %s | %d | %+.2e ± %.1e | %.3f | %.3f | %.3f | %.1f ms |\n", e.name.c_str(),
                e.columns, (mean - Tv) / Tv, 2 * sd / std::sqrt(draws) / Tv, sd / Tv,
                std::sqrt(gerr / draws) / gnorm, cos / draws, 1e3 * secs / draws);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace glass

int main(int argc, char** argv) { return glass::Main(argc, argv); }
