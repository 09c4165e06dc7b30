// The command-line parser (cli/args): CommandSpec declarations parsed with CLI11, help text,
// usage errors with suggestions.
#include "cli/args.h"

#include <gtest/gtest.h>

#include "cli/commands.h"

namespace glass::cli {
namespace {

CommandSpec Spec() {
  CommandSpec spec;
  spec.name = "demo-cmd";
  spec.summary = "a command for the parser's tests";
  spec.Required("mesh", "M", "rest mesh");
  spec.Option("tol", "T", "tolerance", "1e-6");
  spec.Switch("json", "print JSON");
  return spec;
}

TEST(Args, OptionsSwitchesAndInlineValues) {
  Result<Args> a = Args::Parse({"--mesh", "a.obj", "--tol=1e-3", "--json"}, Spec());
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->Get("mesh"), "a.obj");
  EXPECT_EQ(*a->GetDouble("tol", 0), 1e-3);
  EXPECT_TRUE(a->Has("json"));
  EXPECT_FALSE(Args::Parse({"--mesh", "a.obj"}, Spec())->Has("json"));
}

TEST(Args, LastValueOfARepeatedOptionWins) {
  Result<Args> a = Args::Parse({"--mesh", "a.obj", "--mesh", "b.obj"}, Spec());
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->Get("mesh"), "b.obj");
}

TEST(Args, NegativeNumberIsAValue) {
  Result<Args> a = Args::Parse({"--mesh", "a.obj", "--tol", "-1"}, Spec());
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(*a->GetDouble("tol", 0), -1.0);
  EXPECT_EQ(a->GetPositive("tol", 1).status().code(), StatusCode::kUsage);
}

TEST(Args, UnknownOptionSuggestsTheClosest) {
  Result<Args> a = Args::Parse({"--mesh", "a.obj", "--jsn"}, Spec());
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kUsage);
  EXPECT_NE(a.status().message().find("unknown option --jsn (did you mean '--json'?)"),
            std::string::npos)
      << a.status().message();
  // Nothing close: no suggestion.
  a = Args::Parse({"--mesh", "a.obj", "--zzzzzz"}, Spec());
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().message().find("did you mean"), std::string::npos);
}

TEST(Args, StrayPositionalIsAUsageError) {
  Result<Args> a = Args::Parse({"--mesh", "a.obj", "stray"}, Spec());
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kUsage);
  EXPECT_NE(a.status().message().find("unexpected argument 'stray'"), std::string::npos);
  CommandSpec with = Spec();
  with.positional = "FILE…";
  Result<Args> b = Args::Parse({"--mesh", "a.obj", "x", "y"}, with);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->positional(), (std::vector<std::string>{"x", "y"}));
}

TEST(Args, MissingRequiredOrValueIsAUsageError) {
  Result<Args> a = Args::Parse({"--json"}, Spec());
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kUsage);
  EXPECT_NE(a.status().message().find("missing --mesh"), std::string::npos);
  EXPECT_NE(a.status().message().find("usage: glass demo-cmd --mesh M [options]"),
            std::string::npos)
      << a.status().message();
  a = Args::Parse({"--mesh"}, Spec());
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kUsage);
}

TEST(Args, HelpIsAHelpStatusWithEveryOption) {
  for (const char* flag : {"-h", "--help"}) {
    Result<Args> a = Args::Parse({flag}, Spec());  // before the required check
    ASSERT_FALSE(a.ok());
    EXPECT_EQ(a.status().code(), StatusCode::kHelp);
    const std::string& help = a.status().message();
    EXPECT_EQ(help, HelpText(Spec()));
    for (const char* line : {"--mesh M", "rest mesh (required)", "--tol T", "[default 1e-6]",
                             "--json", "a command for the parser's tests"})
      EXPECT_NE(help.find(line), std::string::npos) << line << "\n" << help;
  }
}

// Every real command's spec parses its own --help and declares each option once.
TEST(Args, EveryCommandSpecIsWellFormed) {
  for (CommandSpec (*f)() :
       {AugmentSpec, EvalSpec, BaselineSpec, CompareSpec, EnergySpec, DeformSpec, SolversSpec,
        ProjectSpec, DecimateSpec, TransferSpec, TrainSpec, SampleSpec, InterpolateSpec,
        EncodeSpec, DemoSpec}) {
    const CommandSpec spec = f();
    std::set<std::string> names;
    for (const OptionSpec& o : spec.options) {
      EXPECT_TRUE(names.insert(o.name).second) << spec.name << ": --" << o.name << " twice";
      EXPECT_FALSE(o.help.empty()) << spec.name << ": --" << o.name << " has no help";
    }
    EXPECT_EQ(Args::Parse({"--help"}, spec).status().code(), StatusCode::kHelp) << spec.name;
  }
}

}  // namespace
}  // namespace glass::cli
