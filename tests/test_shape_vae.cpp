// The torch-free VAE API: model files, units, sampling, interpolation, the latent Hessian, and
// one test per bad input.
#include <ATen/Parallel.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <torch/torch.h>

#include <Eigen/Eigenvalues>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "solvers/arap_energy.h"
#include "test_util.h"
#include "vae/model.h"
#include "vae/shape_vae.h"

namespace glass {
namespace {

struct Fixture {
  MatrixX3i F;
  std::vector<MatrixX3d> poses;
  ShapeVae model;
};

Fixture Make(VaeArchitecture arch = VaeArchitecture::kFlat) {
  Fixture f{MatrixX3i(), {}, ShapeVae()};
  f.poses = test::BentTubePoses({0.0, 0.5, 1.0}, 10, 8, &f.F);
  for (MatrixX3d& P : f.poses) P = (P * 3.0).rowwise() + Eigen::RowVector3d(1, 2, 3);
  VaeOptions o;
  o.latent_dim = 4;
  o.architecture = arch;
  o.encoder_hidden = {32};
  o.decoder_hidden = {32, 64};
  Result<ShapeVae> m = ShapeVae::Create(o, f.F, 80, *FitBoundingBox(f.poses), 5);
  EXPECT_TRUE(m.ok()) << m.status().message();
  f.model = *m;
  return f;
}

TEST(ShapeVae, SaveLoadKeepsEverythingAndDecodesBitIdentically) {
  for (VaeArchitecture arch : {VaeArchitecture::kFlat, VaeArchitecture::kPointMlp}) {
    Fixture f = Make(arch);
    TrainOptions t;
    t.epochs = 3;
    ASSERT_TRUE(f.model.Train(f.poses, t).ok());
    const std::string path = test::TempDir() + "/model.pt";
    ASSERT_TRUE(f.model.Save(path).ok());
    Result<ShapeVae> back = ShapeVae::Load(path);
    ASSERT_TRUE(back.ok()) << back.status().message();
    EXPECT_EQ(back->faces(), f.F);
    EXPECT_EQ(back->num_vertices(), 80);
    EXPECT_EQ(back->latent_dim(), 4);
    EXPECT_EQ(back->options().architecture, arch);
    EXPECT_EQ(back->options().decoder_hidden, (std::vector<int64_t>{32, 64}));
    EXPECT_EQ(back->normalization().center, f.model.normalization().center);
    EXPECT_EQ(back->normalization().scale, f.model.normalization().scale);
    EXPECT_EQ(back->epochs_trained(), 3);
    const Eigen::MatrixXd Z = f.model.SampleCodes(4, 9);
    const std::vector<MatrixX3d> a = f.model.Decode(Z), b = back->Decode(Z);
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]);
    EXPECT_EQ(*f.model.Encode(f.poses), *back->Encode(f.poses));
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  }
}

// Library calls leave torch's global generator alone: creating and training a model neither
// reseeds nor advances it (the process's own draws are unchanged), and the model's weights are
// still those of torch::manual_seed(seed) + construction, so seeded results did not move.
TEST(ShapeVae, CreateAndTrainLeaveTheGlobalGeneratorAlone) {
  torch::manual_seed(1234);
  const torch::Tensor expected = torch::randn({8}, torch::kDouble);
  torch::manual_seed(1234);
  Fixture f = Make();
  TrainOptions t;
  t.epochs = 3;
  t.seed = 99;
  t.sigma = 0.1;
  t.limp_weight = 0.5;  // every random draw of a step: codes, probes, LIMP pairs
  ASSERT_TRUE(f.model.Train(f.poses, t).ok());
  EXPECT_TRUE(torch::equal(torch::randn({8}, torch::kDouble), expected));
  // Control: a draw in between does move it, so the check above can fail.
  torch::manual_seed(1234);
  (void)torch::rand({1});
  EXPECT_FALSE(torch::equal(torch::randn({8}, torch::kDouble), expected));
  // The weights of Create(seed 5) are those of manual_seed(5) + Vae(options): the same decode.
  VaeOptions o;
  o.num_vertices = 80;
  o.latent_dim = 4;
  o.encoder_hidden = {32};
  o.decoder_hidden = {32, 64};
  torch::manual_seed(5);
  Vae direct(o);
  const Fixture g = Make();
  const Eigen::MatrixXd Z = Eigen::MatrixXd::Constant(1, 4, 0.7);
  const std::vector<MatrixX3d> mine = g.model.DecodeNormalized(Z);
  torch::NoGradGuard no_grad;
  const auto dtype = direct->parameters().front().scalar_type();
  const torch::Tensor x = direct->Decode(torch::full({1, 4}, 0.7, dtype)).to(torch::kDouble);
  ASSERT_EQ(x.numel(), 240);
  double worst = 0;
  for (int v = 0; v < 80; ++v)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(x[0][v][c].item<double>() - mine[0](v, c)));
  EXPECT_EQ(worst, 0.0);
  // Control: another seed's weights decode differently.
  torch::manual_seed(6);
  Vae other(o);
  const torch::Tensor y = other->Decode(torch::full({1, 4}, 0.7, dtype)).to(torch::kDouble);
  EXPECT_GT((y - x).abs().max().item<double>(), 1e-3);
}

// Thread counts are the calling thread's: ScopedThreads sets and restores only its own, and a
// training on 1 thread leaves the process's default (what a new thread gets) as it was.
TEST(ShapeVae, ThreadCountsStayThreadLocal) {
  auto fresh_thread_count = [] {
    int n = 0;
    std::thread([&] { n = at::get_num_threads(); }).join();
    return n;
  };
  const int process_default = fresh_thread_count();
  const int mine = at::get_num_threads();
  {
    const ScopedThreads three(3);
    EXPECT_EQ(at::get_num_threads(), 3);
    EXPECT_EQ(fresh_thread_count(), process_default);
  }
  EXPECT_EQ(at::get_num_threads(), mine);
  Fixture f = Make();
  TrainOptions t;
  t.epochs = 2;
  t.threads = process_default == 1 ? 2 : 1;  // not the default, so a leak would show
  ASSERT_TRUE(f.model.Train(f.poses, t).ok());
  EXPECT_EQ(at::get_num_threads(), mine);
  EXPECT_EQ(fresh_thread_count(), process_default);
  // Control: the process-wide setter does change what a new thread gets.
  torch::set_num_threads(process_default + 1);
  EXPECT_EQ(fresh_thread_count(), process_default + 1);
  torch::set_num_threads(process_default);
}

TEST(ShapeVae, DecodeIsInDataUnits) {
  Fixture f = Make();
  const Eigen::MatrixXd Z = f.model.SampleCodes(2, 1);
  const std::vector<MatrixX3d> data = f.model.Decode(Z), norm = f.model.DecodeNormalized(Z);
  for (size_t i = 0; i < data.size(); ++i)
    EXPECT_LT((f.model.normalization().Apply(data[i]) - norm[i]).cwiseAbs().maxCoeff(), 1e-12);
  // The dataset transform: union bounding box centred, diagonal 1.
  const MatrixX3d n0 = f.model.normalization().Apply(f.poses[0]);
  EXPECT_LE(n0.cwiseAbs().maxCoeff(), 0.5);
}

TEST(ShapeVae, SampleCodesAreSeededAndScaled) {
  Fixture f = Make();
  EXPECT_EQ(f.model.SampleCodes(3, 7), f.model.SampleCodes(3, 7));
  EXPECT_NE(f.model.SampleCodes(3, 7), f.model.SampleCodes(3, 8));
  const Eigen::MatrixXd Z = f.model.SampleCodes(20000, 1, 0.1);
  EXPECT_NEAR(Z.mean(), 0.0, 3e-3);
  EXPECT_NEAR(std::sqrt(Z.array().square().mean()), 0.1, 2e-3);
}

TEST(ShapeVae, InterpolationHasExactEndpointsAndEqualSteps) {
  Eigen::VectorXd a(3), b(3);
  a << 1, 2, 3;
  b << -1, 0, 5;
  const Eigen::MatrixXd Z = ShapeVae::InterpolateCodes(a, b, 5);
  EXPECT_EQ(Z.row(0).transpose(), a);
  EXPECT_EQ(Z.row(4).transpose(), b);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR((Z.row(i + 1) - Z.row(i)).norm(), (b - a).norm() / 4, 1e-15);
}

// H̄ of the relative energy, from the API: z ↦ E(D(z) | D(z0)) / Σw‖e‖² has it as Hessian.
TEST(ShapeVae, LatentHessianIsTheHessianOfTheRelativeEnergy) {
  Fixture f = Make();
  const Eigen::VectorXd z0 = f.model.SampleCodes(1, 2).row(0).transpose();
  const Eigen::MatrixXd H = f.model.LatentHessian(z0);
  ASSERT_EQ(H.rows(), 4);
  EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-14 * H.cwiseAbs().maxCoeff());
  const MatrixX3d X0 = f.model.DecodeNormalized(z0.transpose())[0];
  const ArapEnergy E(X0, f.F);
  // Float weights limit the decode to ~1e-7 relative, so the stencil cannot be tiny; at h = 0.01
  // the quartic term and float noise stay below 0.2%.
  for (int a = 0; a < 4; ++a) {
    const double h = 0.01;
    Eigen::MatrixXd Zp = z0.transpose(), Zm = z0.transpose();
    Zp(0, a) += h;
    Zm(0, a) -= h;
    const double fd = (E.RelativeValue(f.model.DecodeNormalized(Zp)[0]) +
                       E.RelativeValue(f.model.DecodeNormalized(Zm)[0])) /
                      (h * h);
    EXPECT_NEAR(fd, H(a, a), 2e-3 * H(a, a)) << "axis " << a;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-9 * es.eigenvalues().maxCoeff())
      << es.eigenvalues().transpose();
}

// The secant Jacobian (secant_step ε): H̄ and G equal JᵀHJ/Σw‖e‖² and JᵀJ/#V built here from the
// decodes of z0 ± εe_k and the foundation's exact Hessian; they tend to the exact-Jacobian ones
// as ε → 0, and at ε = 0.25 they differ from them (the decoder is not linear over ±0.25), so a
// secant_step that were ignored would fail.
TEST(ShapeVae, SecantLatentHessianIsJtHJOfTheDecodersSecantAndTendsToTheExactOne) {
  Fixture f = Make();
  const Eigen::VectorXd z0 = f.model.SampleCodes(1, 2).row(0).transpose();
  const int K = 4;
  const MatrixX3d X0 = f.model.DecodeNormalized(z0.transpose())[0];
  const ArapEnergy E(X0, f.F);
  const Eigen::SparseMatrix<double> H = E.Hessian(X0);
  const double eps = 0.25;
  Eigen::MatrixXd J(3 * X0.rows(), K);
  for (int k = 0; k < K; ++k) {
    Eigen::MatrixXd Z(2, K);
    Z.row(0) = z0.transpose();
    Z.row(1) = z0.transpose();
    Z(0, k) += eps;
    Z(1, k) -= eps;
    const std::vector<MatrixX3d> D = f.model.DecodeNormalized(Z);
    const MatrixX3d d = (D[0] - D[1]) / (2 * eps);
    J.col(k) = Eigen::Map<const Eigen::VectorXd>(d.data(), d.size());  // row-major: 3i + c
  }
  const Eigen::MatrixXd Hbar = J.transpose() * (H * J) / E.rest_norm();
  const Eigen::MatrixXd Gbar = J.transpose() * J / static_cast<double>(X0.rows());
  Eigen::MatrixXd G;
  const Eigen::MatrixXd Hs = f.model.LatentHessian(z0, WeightType::kCotangentClamped, &G, eps);
  EXPECT_LT((Hs - Hbar).norm(), 1e-5 * Hbar.norm()) << Hs << "\n\n" << Hbar;
  EXPECT_LT((G - Gbar).norm(), 1e-5 * Gbar.norm());
  EXPECT_LT((Hs - Hs.transpose()).cwiseAbs().maxCoeff(), 1e-14 * Hs.cwiseAbs().maxCoeff());

  Eigen::MatrixXd G0, Gt;
  const Eigen::MatrixXd H0 = f.model.LatentHessian(z0, WeightType::kCotangentClamped, &G0);
  EXPECT_GT((Hs - H0).norm(), 1e-2 * H0.norm()) << "the secant over +-0.25 is not the derivative";
  // Float decoding: J's entries carry ~1e-7/ε of noise, 1e-4 at ε = 1e-3.
  const Eigen::MatrixXd Ht = f.model.LatentHessian(z0, WeightType::kCotangentClamped, &Gt, 1e-3);
  EXPECT_LT((Ht - H0).norm(), 1e-2 * H0.norm());
  EXPECT_LT((Gt - G0).norm(), 1e-2 * G0.norm());
}

// LatentEnergy: the smallest relative energy against the rest poses, evaluated in data units
// with the foundation's energy, and its gradient in z against central differences (float model:
// the tolerance is that of single-precision decoding).
TEST(ShapeVae, LatentEnergyIsTheSmallestRelativeEnergyAndItsGradient) {
  Fixture f = Make();
  std::mt19937 rng(13);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd Z(3, 4);
  for (Eigen::Index i = 0; i < Z.size(); ++i) Z.data()[i] = 0.5 * normal(rng);
  Eigen::MatrixXd G;
  Result<Eigen::VectorXd> U = f.model.LatentEnergy(Z, f.poses, &G);
  ASSERT_TRUE(U.ok()) << U.status().message();
  const std::vector<MatrixX3d> X = f.model.Decode(Z);
  for (int m = 0; m < 3; ++m) {
    double best = 1e300;
    for (const MatrixX3d& R : f.poses)
      best = std::min(best, ArapEnergy(R, f.F).RelativeValue(X[m]));
    EXPECT_NEAR((*U)(m), best, 1e-5 * best) << m;
  }
  Result<Eigen::VectorXd> plain = f.model.LatentEnergy(Z, f.poses);
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(*plain, *U);
  const double h = 1e-3;  // float decoding: noise ~1e-7·E, far below h² curvature terms
  for (int k = 0; k < 4; ++k) {
    Eigen::MatrixXd Zp = Z, Zm = Z;
    Zp.col(k).array() += h;
    Zm.col(k).array() -= h;
    const Eigen::VectorXd fd =
        (*f.model.LatentEnergy(Zp, f.poses) - *f.model.LatentEnergy(Zm, f.poses)) / (2 * h);
    for (int m = 0; m < 3; ++m)
      EXPECT_NEAR(G(m, k), fd(m), 1e-2 * G.row(m).cwiseAbs().maxCoeff()) << m << "," << k;
  }
}

TEST(ShapeVaeBadInput, LatentEnergyRejectsWrongSizes) {
  Fixture f = Make();
  EXPECT_NE(f.model.LatentEnergy(Eigen::MatrixXd::Zero(2, 3), f.poses)
                .status()
                .message()
                .find("latent size"),
            std::string::npos);
  EXPECT_FALSE(f.model.LatentEnergy(Eigen::MatrixXd::Zero(2, 4), {}).ok());
  EXPECT_NE(f.model.LatentEnergy(Eigen::MatrixXd::Zero(2, 4), {MatrixX3d::Zero(5, 3)})
                .status()
                .message()
                .find("vertices"),
            std::string::npos);
}

TEST(ShapeVaeBadInput, MissingModelFileIsNamed) {
  const Result<ShapeVae> m = ShapeVae::Load("/nonexistent/model.pt");
  EXPECT_EQ(m.status().code(), StatusCode::kIoError);
  EXPECT_NE(m.status().message().find("/nonexistent/model.pt"), std::string::npos);
}

// A directory or a device is not opened as a model: each gets its own message, naming the path.
TEST(ShapeVaeBadInput, DirectoryOrDeviceIsNotAModelFile) {
  const std::string dir = test::TempDir();
  const Result<ShapeVae> d = ShapeVae::Load(dir);
  EXPECT_EQ(d.status().code(), StatusCode::kIoError);
  EXPECT_NE(d.status().message().find(dir + ": is a directory"), std::string::npos)
      << d.status().message();
  const Result<ShapeVae> n = ShapeVae::Load("/dev/null");
  EXPECT_EQ(n.status().code(), StatusCode::kIoError);
  EXPECT_NE(n.status().message().find("/dev/null: not a regular file"), std::string::npos)
      << n.status().message();
}

TEST(ShapeVaeBadInput, NotAModelFile) {
  const std::string path = test::TempDir() + "/model.pt";
  test::WriteText(path, "v 0 0 0\n");
  const Result<ShapeVae> m = ShapeVae::Load(path);
  EXPECT_EQ(m.status().code(), StatusCode::kParseError);
  EXPECT_NE(m.status().message().find(path), std::string::npos);
}

TEST(ShapeVaeBadInput, TruncatedModelFile) {
  Fixture f = Make();
  const std::string path = test::TempDir() + "/model.pt";
  ASSERT_TRUE(f.model.Save(path).ok());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) / 2);
  const Result<ShapeVae> m = ShapeVae::Load(path);
  EXPECT_EQ(m.status().code(), StatusCode::kParseError);
  EXPECT_NE(m.status().message().find("truncated"), std::string::npos) << m.status().message();
}

// A full disk while a model is saved (simulated with a file-size limit, writes past it fail with
// EFBIG): a clean IoError, no temporary left behind, an existing model file untouched.
TEST(ShapeVaeBadInput, SavingOnAFullDiskIsAnErrorAndLeavesNothing) {
  Fixture f = Make();
  const std::string dir = test::TempDir();
  const std::string path = dir + "/model.pt";
  test::WriteText(path, "the previous model");
  struct rlimit old;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const Status s = f.model.Save(path);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &old), 0);
  std::signal(SIGXFSZ, old_handler);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1) << "the temporary was removed";
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "the previous model");
}

TEST(ShapeVaeBadInput, TorchFileThatIsNotAGlassModel) {
  const std::string path = test::TempDir() + "/other.pt";
  torch::serialize::OutputArchive a;
  a.write("x", torch::ones({2}));
  a.save_to(path);
  const Result<ShapeVae> m = ShapeVae::Load(path);
  EXPECT_NE(m.status().message().find("not a glass model file"), std::string::npos)
      << m.status().message();
}

TEST(ShapeVaeBadInput, EncodeWithTheWrongVertexCount) {
  Fixture f = Make();
  const Result<Eigen::MatrixXd> z = f.model.Encode({MatrixX3d::Zero(10, 3)});
  EXPECT_EQ(z.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(z.status().message().find("has 10 vertices, the model 80"), std::string::npos);
}

TEST(ShapeVaeBadInput, CreateRejectsBadOptionsAndFaces) {
  Fixture f = Make();
  VaeOptions o;
  o.latent_dim = 0;
  EXPECT_FALSE(ShapeVae::Create(o, f.F, 80, {}).ok());
  o = VaeOptions();
  o.decoder_hidden = {};
  EXPECT_FALSE(ShapeVae::Create(o, f.F, 80, {}).ok());
  o = VaeOptions();
  o.architecture = VaeArchitecture::kPointMlp;
  o.point_hidden = {16, 0};
  EXPECT_NE(ShapeVae::Create(o, f.F, 80, {}).status().message().find("vae.point_hidden"),
            std::string::npos);
  EXPECT_FALSE(ShapeVae::Create(VaeOptions(), f.F, 50, {}).ok()) << "faces index past 50";
  EXPECT_FALSE(ShapeVae::Create(VaeOptions(), f.F, 80, {}, 0, "cuda:x").ok());
}

TEST(ShapeVaeBadInput, SaveIntoAMissingFolderLeavesNothing) {
  Fixture f = Make();
  const Status s = f.model.Save("/nonexistent/dir/model.pt");
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("/nonexistent/dir/model.pt"), std::string::npos);
}

}  // namespace
}  // namespace glass
