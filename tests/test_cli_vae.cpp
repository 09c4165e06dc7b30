// glass train / sample / interpolate / encode as a user runs them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "io/dataset.h"
#include "io/atomic_file.h"
#include "io/mesh_io.h"
#include "io/npz.h"
#include "io/text_arrays.h"
#include "test_util.h"
#include "vae/shape_vae.h"

namespace glass {
namespace {

using test::RunGlass;
namespace fs = std::filesystem;

// Four bent-tube poses written as OBJ files; returns the folder.
std::string Poses() {
  const std::string dir = test::TempDir() + "/poses";
  fs::create_directories(dir);
  MatrixX3i F;
  const std::vector<MatrixX3d> poses = test::BentTubePoses({0.0, 0.3, 0.6, 0.9}, 10, 8, &F);
  for (size_t i = 0; i < poses.size(); ++i)
    EXPECT_TRUE(WriteMesh(dir + "/" + std::to_string(i) + ".obj", {poses[i], F}).ok());
  return dir;
}

const char* kSmall =
    R"({"vae": {"latent_dim": 4, "encoder_hidden": [32], "decoder_hidden": [32, 64]},
  "train": {"epochs": 4, "batch_size": 2, "sigma": 1e-3, "seed": 3}})";

TEST(CliVae, TrainSampleInterpolateEncode) {
  const std::string data = Poses(), dir = test::TempDir();
  test::WriteText(dir + "/c.json", kSmall);
  const auto train = RunGlass("train --data " + data + " --out " + dir + "/m.pt --config " + dir +
                              "/c.json --epochs 3");
  ASSERT_EQ(train.code, 0) << train.output;
  EXPECT_NE(train.output.find("epoch 3/3"), std::string::npos) << train.output;
  EXPECT_NE(train.output.find("ETA"), std::string::npos);
  Result<ShapeVae> m = ShapeVae::Load(dir + "/m.pt");
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ(m->latent_dim(), 4);
  EXPECT_EQ(m->epochs_trained(), 3);  // the flag overrides the config
  // The resolved config was written beside the model and is itself a valid config.
  ASSERT_TRUE(fs::exists(dir + "/m.pt.config.json"));
  const auto again = RunGlass("sample --model " + dir + "/m.pt --count 3 --seed 5 --out " + dir +
                              "/s --config " + dir + "/m.pt.config.json --npz");
  ASSERT_EQ(again.code, 0) << again.output;
  Result<Dataset> samples = LoadDataset(dir + "/s");
  ASSERT_TRUE(samples.ok()) << samples.status().message();
  EXPECT_EQ(samples->num_poses(), 3);
  EXPECT_EQ(samples->F, m->faces());
  // --npz: the same shapes, bit for bit, in one archive.
  Result<ShapeArrays> npz = ReadShapesNpz(dir + "/s/shapes.npz");
  ASSERT_TRUE(npz.ok()) << npz.status().message();
  ASSERT_EQ(npz->shapes.size(), 3u);
  EXPECT_EQ(npz->F, m->faces());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(npz->shapes[i], samples->poses[i]);
  EXPECT_EQ(npz->ids, (std::vector<int64_t>{0, 1, 2}));
  // Same seed → the library's samples, to float rounding (another process may take another
  // GEMM kernel path; within a process decodes are bit-identical, test_shape_vae).
  const std::vector<MatrixX3d> lib = m->Decode(m->SampleCodes(3, 5));
  for (int i = 0; i < 3; ++i)
    EXPECT_LT((samples->poses[i] - lib[i]).cwiseAbs().maxCoeff(),
              1e-5 * lib[i].cwiseAbs().maxCoeff());

  const auto interp = RunGlass("interpolate --model " + dir + "/m.pt --from " + data +
                               "/0.obj --to " + data + "/3.obj --frames 5 --out " + dir + "/i");
  ASSERT_EQ(interp.code, 0) << interp.output;
  Result<Dataset> frames = LoadDataset(dir + "/i");
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ(frames->num_poses(), 5);

  const auto enc =
      RunGlass("encode --model " + dir + "/m.pt --data " + data + " --out " + dir + "/codes.csv");
  ASSERT_EQ(enc.code, 0) << enc.output;
  // One codes.csv schema everywhere: id = the mesh's file stem (encode) or the written file's.
  Result<std::string> text = ReadFileToString(dir + "/codes.csv");
  ASSERT_TRUE(text.ok());
  EXPECT_EQ(text->substr(0, text->find('\n')), "id,z_0,z_1,z_2,z_3");
  Result<Codes> codes = ParseCodesCsv(*text, "codes.csv");
  ASSERT_TRUE(codes.ok()) << codes.status().message();
  EXPECT_EQ(codes->ids, (std::vector<std::string>{"0", "1", "2", "3"}));
  Result<std::string> sampled = ReadFileToString(dir + "/s/codes.csv");
  ASSERT_TRUE(sampled.ok());
  Result<Codes> sample_codes = ParseCodesCsv(*sampled, "s/codes.csv");
  ASSERT_TRUE(sample_codes.ok()) << sample_codes.status().message();
  for (const std::string& id : sample_codes->ids)
    EXPECT_TRUE(fs::exists(dir + "/s/" + id + ".obj")) << id;
  // Warm start continues from the model.
  const auto warm = RunGlass("train --data " + data + " --out " + dir + "/m2.pt --init " + dir +
                             "/m.pt --epochs 2");
  ASSERT_EQ(warm.code, 0) << warm.output;
  EXPECT_EQ(ShapeVae::Load(dir + "/m2.pt")->epochs_trained(), 5);
}

TEST(CliVaeBadInput, UnknownConfigKeyIsNamed) {
  const std::string dir = test::TempDir();
  test::WriteText(dir + "/c.json", R"({"train": {"epocs": 3}})");
  const auto r =
      RunGlass("train --data " + Poses() + " --out " + dir + "/m.pt --config " + dir + "/c.json");
  EXPECT_EQ(r.code, 1) << r.output;  // a bad file is bad data, not a usage error
  EXPECT_NE(r.output.find("c.json: train: unknown key 'epocs'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir + "/m.pt"));
}

TEST(CliVaeBadInput, CudaRequestedWithoutCuda) {
  const std::string dir = test::TempDir();
  const auto r = RunGlass("train --data " + Poses() + " --out " + dir + "/m.pt --device cuda");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("no CUDA"), std::string::npos) << r.output;
}

TEST(CliVaeBadInput, MissingModel) {
  const auto r = RunGlass("sample --model /nonexistent.pt --count 2 --out /tmp/x");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("/nonexistent.pt"), std::string::npos) << r.output;
}

TEST(CliVaeBadInput, InterpolateEndpointOfAnotherMesh) {
  const std::string data = Poses(), dir = test::TempDir();
  test::WriteText(dir + "/c.json", kSmall);
  ASSERT_EQ(RunGlass("train --data " + data + " --out " + dir + "/m.pt --config " + dir +
                     "/c.json --epochs 1")
                .code,
            0);
  MatrixX3i F;
  const std::vector<MatrixX3d> other = test::BentTubePoses({0.0}, 9, 8, &F);
  ASSERT_TRUE(WriteMesh(dir + "/other.obj", {other[0], F}).ok());
  const auto r = RunGlass("interpolate --model " + dir + "/m.pt --from " + dir +
                          "/other.obj --to " + data + "/0.obj --frames 3 --out " + dir + "/i");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("other.obj"), std::string::npos) << r.output;
}

TEST(CliVaeBadInput, BadCountAndFrames) {
  EXPECT_EQ(RunGlass("sample --model x.pt --count 0 --out /tmp/x").code, 2);
  EXPECT_EQ(RunGlass("interpolate --model x.pt --from a --to b --frames 1 --out /tmp/x").code, 2);
}

}  // namespace
}  // namespace glass
