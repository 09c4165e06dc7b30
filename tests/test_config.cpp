// Config files: typed reads, unknown keys and bad values are errors naming the file and key, and
// the resolved config round-trips.
#include <gtest/gtest.h>

#include <functional>

#include "io/config.h"
#include "test_util.h"
#include "vae/model.h"
#include "vae/options.h"

namespace glass {
namespace {

Result<ConfigNode> P(const std::string& text) { return ConfigNode::Parse(text, "c.json"); }

TEST(Config, ReadsTypedValuesAndSections) {
  Result<ConfigNode> c = P(R"({"train": {"epochs": 7, "sigma": 0.5, "device": "cpu"},
                                "vae": {"latent_dim": 8, "architecture": "point-mlp",
                                        "decoder_hidden": [4, 5], "normalize_codes": true}})");
  ASSERT_TRUE(c.ok()) << c.status().message();
  TrainOptions t;
  VaeOptions v;
  Result<ConfigNode> ts = c->Section("train"), vs = c->Section("vae");
  ASSERT_TRUE(ReadConfig(*ts, &t).ok());
  ASSERT_TRUE(ReadConfig(*vs, &v).ok());
  EXPECT_EQ(t.epochs, 7);
  EXPECT_EQ(t.sigma, 0.5);
  EXPECT_EQ(t.batch_size, 16);  // absent keys keep their defaults
  EXPECT_EQ(v.latent_dim, 8);
  EXPECT_EQ(v.architecture, VaeArchitecture::kPointMlp);
  EXPECT_EQ(v.decoder_hidden, (std::vector<int64_t>{4, 5}));
  EXPECT_TRUE(v.normalize_codes);
  EXPECT_TRUE(c->CheckAllRead().ok());
}

TEST(ConfigBadInput, UnknownKeyIsNamedWithItsSection) {
  Result<ConfigNode> c = P(R"({"train": {"epochs": 7, "epoch": 3}})");
  ASSERT_TRUE(c.ok());
  TrainOptions t;
  Result<ConfigNode> ts = c->Section("train");
  ASSERT_TRUE(ReadConfig(*ts, &t).ok());
  const Status s = c->CheckAllRead();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("c.json: train: unknown key 'epoch'"), std::string::npos)
      << s.message();
}

// The suggestion comes from the keys the readers asked for, present in the file or not.
TEST(ConfigBadInput, UnknownKeySuggestsTheClosestKnownKey) {
  Result<ConfigNode> c = P(R"({"trian": {}, "train": {"learning_rat": 0.1}})");
  ASSERT_TRUE(c.ok());
  TrainOptions t;
  Result<ConfigNode> ts = c->Section("train");
  ASSERT_TRUE(ReadConfig(*ts, &t).ok());
  EXPECT_NE(c->CheckAllRead().message().find("unknown key 'trian' (did you mean 'train'?)"),
            std::string::npos)
      << c->CheckAllRead().message();
  Result<ConfigNode> d = P(R"({"train": {"learning_rat": 0.1}})");
  ASSERT_TRUE(ReadConfig(*d->Section("train"), &t).ok());
  EXPECT_NE(d->CheckAllRead().message().find(
                "unknown key 'learning_rat' (did you mean 'learning_rate'?)"),
            std::string::npos)
      << d->CheckAllRead().message();
}

TEST(ConfigBadInput, UnknownSectionIsAnError) {
  Result<ConfigNode> c = P(R"({"trian": {}})");
  ASSERT_TRUE(c.ok());
  EXPECT_NE(c->CheckAllRead().message().find("unknown key 'trian'"), std::string::npos);
}

TEST(ConfigBadInput, WrongTypeNamesKeyAndValue) {
  Result<ConfigNode> c = P(R"({"epochs": "many"})");
  ASSERT_TRUE(c.ok());
  int64_t e = 1;
  const Status s = c->Read("epochs", &e);
  EXPECT_NE(s.message().find("'epochs' must be an integer, got \"many\""), std::string::npos)
      << s.message();
  EXPECT_EQ(e, 1);
  double d;
  EXPECT_FALSE(P(R"({"x": [1]})")->Read("x", &d).ok());
  int i;
  EXPECT_FALSE(P(R"({"x": 1.5})")->Read("x", &i).ok());
  EXPECT_FALSE(P(R"({"x": 99999999999})")->Read("x", &i).ok());
}

TEST(ConfigBadInput, BadEnumValueListsTheValidOnes) {
  Result<ConfigNode> c = P(R"({"architecture": "transformer"})");
  VaeOptions v;
  const Status s = ReadConfig(*c, &v);
  EXPECT_NE(s.message().find("'transformer' is not one of flat, point-mlp"), std::string::npos)
      << s.message();
}

TEST(ConfigBadInput, SectionThatIsNotAnObject) {
  Result<ConfigNode> c = P(R"({"train": 3})");
  EXPECT_FALSE(c->Section("train").ok());
}

TEST(ConfigBadInput, InvalidJsonAndNonObjectTopLevel) {
  EXPECT_EQ(P("{\"a\": ").status().code(), StatusCode::kParseError);
  EXPECT_EQ(P("[1, 2]").status().code(), StatusCode::kParseError);
}

TEST(ConfigBadInput, MissingFileIsNamed) {
  const Result<ConfigNode> c = ConfigNode::ReadFile("/nonexistent/glass.json");
  EXPECT_EQ(c.status().code(), StatusCode::kIoError);
  EXPECT_NE(c.status().message().find("/nonexistent/glass.json"), std::string::npos);
}

TEST(Config, WrittenConfigReadsBackExactly) {
  TrainOptions t;
  t.sigma = 0.1 + 0.2;  // not a short decimal
  t.energy_penalty = EnergyPenalty::kPower;
  t.seed = 123456789012345;
  ConfigNode out;
  WriteConfig(t, &out);
  const std::string path = test::TempDir() + "/c.json";
  test::WriteText(path, out.Dump());
  Result<ConfigNode> in = ConfigNode::ReadFile(path);
  ASSERT_TRUE(in.ok());
  TrainOptions back;
  ASSERT_TRUE(ReadConfig(*in, &back).ok());
  EXPECT_EQ(back.sigma, t.sigma);
  EXPECT_EQ(back.energy_penalty, EnergyPenalty::kPower);
  EXPECT_EQ(back.seed, t.seed);
  EXPECT_TRUE(in->CheckAllRead().ok()) << "every written key is a known key";
}

TEST(ConfigBadInput, ANumberBeyondDoubleIsAParseErrorNamingTheFile) {
  Result<ConfigNode> c = P(R"({"train": {"learning_rate": 1e400}})");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kParseError);
  EXPECT_NE(c.status().message().find("c.json"), std::string::npos) << c.status().message();
}

// Sizes are checked before any tensor exists: each of these once crashed or tried to allocate
// terabytes.
TEST(ConfigBadInput, VaeSizesOutOfRangeAreErrorsBeforeAllocation) {
  struct Case {
    std::function<void(VaeOptions*)> edit;
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](VaeOptions* v) { v->latent_dim = 1000000000; }, "vae.latent_dim = 1000000000"},
      {[](VaeOptions* v) { v->encoder_hidden = {}; }, "encoder_hidden must not be empty"},
      {[](VaeOptions* v) {
         v->decoder_hidden = {1000000, 1000000};
       },
       "width 1000000"},
      {[](VaeOptions* v) { v->decoder_hidden = {0}; }, "width 0"},
      {[](VaeOptions* v) {
         v->num_vertices = 100000;
         v->decoder_hidden = {65536, 65536};
       },
       "weights at 100000 vertices"},
  };
  for (const Case& c : cases) {
    VaeOptions v;
    c.edit(&v);
    const Status s = v.Validate();
    ASSERT_FALSE(s.ok()) << c.message;
    EXPECT_NE(s.message().find(c.message), std::string::npos) << s.message();
  }
  // The count is the model's own: both architectures, against the torch module's parameters.
  for (VaeArchitecture arch : {VaeArchitecture::kFlat, VaeArchitecture::kPointMlp}) {
    VaeOptions o;
    o.num_vertices = 50;
    o.architecture = arch;
    EXPECT_TRUE(o.Validate().ok());
    Vae model(o);
    double n = 0;
    for (const torch::Tensor& p : model->parameters()) n += static_cast<double>(p.numel());
    EXPECT_EQ(o.ParameterCount(), n) << static_cast<int>(arch);
  }
}

}  // namespace
}  // namespace glass
