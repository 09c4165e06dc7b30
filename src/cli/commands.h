// The glass subcommands. Each takes the arguments after its name and returns the exit code
// (0 success, 1 failure with a message on stderr, 2 usage error).
#pragma once

#include <string>
#include <vector>

#include "cli/args.h"

namespace glass::cli {

// Each command's interface (options, help), declared once.
CommandSpec EnergySpec();
CommandSpec DeformSpec();
CommandSpec DemoSpec();
CommandSpec SolversSpec();
CommandSpec ProjectSpec();
CommandSpec DecimateSpec();
CommandSpec TransferSpec();
CommandSpec TrainSpec();
CommandSpec SampleSpec();
CommandSpec InterpolateSpec();
CommandSpec EncodeSpec();
CommandSpec AugmentSpec();
CommandSpec EvalSpec();
CommandSpec BaselineSpec();
CommandSpec CompareSpec();

int RunEnergy(const std::vector<std::string>& argv);
int RunDeform(const std::vector<std::string>& argv);
int RunDemo(const std::vector<std::string>& argv);
int RunSolvers(const std::vector<std::string>& argv);
int RunProject(const std::vector<std::string>& argv);
int RunDecimate(const std::vector<std::string>& argv);
int RunTransfer(const std::vector<std::string>& argv);
int RunTrain(const std::vector<std::string>& argv);
int RunSample(const std::vector<std::string>& argv);
int RunInterpolate(const std::vector<std::string>& argv);
int RunEncode(const std::vector<std::string>& argv);
int RunAugment(const std::vector<std::string>& argv);
int RunEval(const std::vector<std::string>& argv);
int RunBaseline(const std::vector<std::string>& argv);
int RunCompare(const std::vector<std::string>& argv);

}  // namespace glass::cli
