// glass: GLASS shape augmentation on exact ARAP solvers. Dispatches to the subcommands.
#include <iostream>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "common/process.h"
#include "common/suggest.h"

namespace {

using glass::cli::CommandSpec;

struct Command {
  CommandSpec (*spec)();
  int (*run)(const std::vector<std::string>&);
};

// In the order `glass help` lists them.
const std::vector<Command>& Commands() {
  namespace c = glass::cli;
  static const std::vector<Command> commands = {
      {c::AugmentSpec, c::RunAugment},
      {c::EvalSpec, c::RunEval},
      {c::BaselineSpec, c::RunBaseline},
      {c::CompareSpec, c::RunCompare},
      {c::EnergySpec, c::RunEnergy},
      {c::DeformSpec, c::RunDeform},
      {c::SolversSpec, c::RunSolvers},
      {c::ProjectSpec, c::RunProject},
      {c::DecimateSpec, c::RunDecimate},
      {c::TransferSpec, c::RunTransfer},
      {c::TrainSpec, c::RunTrain},
      {c::SampleSpec, c::RunSample},
      {c::InterpolateSpec, c::RunInterpolate},
      {c::EncodeSpec, c::RunEncode},
      {c::DemoSpec, c::RunDemo},
  };
  return commands;
}

std::string Usage() {
  std::string text =
      "glass — augment a handful of poses of one mesh into many plausible poses\n\n"
      "usage: glass <command> [options]     glass <command> --help / glass help <command>: its "
      "options\n\ncommands:\n";
  for (const Command& c : Commands()) {
    const CommandSpec spec = c.spec();
    std::string name = "  " + spec.name;
    name += std::string(name.size() < 14 ? 14 - name.size() : 1, ' ');
    text += name + glass::cli::Wrap(spec.summary, 14, 100) + "\n";
  }
  text +=
      "  help [CMD]  this text, or CMD's options\n\n"
      "Exit codes: 0 success, 1 failure (bad data included), 2 usage error, 130 after Ctrl-C.\n";
  return text;
}

const Command* Find(const std::string& name) {
  for (const Command& c : Commands())
    if (c.spec().name == name) return &c;
  return nullptr;
}

std::string Suggestion(const std::string& name) {
  std::vector<std::string> names;
  for (const Command& c : Commands()) names.push_back(c.spec().name);
  return glass::DidYouMean(name, names);
}

int Dispatch(std::vector<std::string> args);

}  // namespace

// One top-level handler: an exception that escaped a command (a bug, or a library's allocation
// failure) is a message and exit 1, never an abort.
int main(int argc, char** argv) {
  glass::ConfigureProcess();  // OpenBLAS single-threaded, large blocks kept: main's to decide
  // Under mpirun/srun: one MPI session for the process (augment and compare use its ranks).
  std::unique_ptr<glass::MpiSession> mpi;
  if (glass::LaunchedByMpi()) {
    auto session = glass::MpiSession::Start(&argc, &argv, 600.0);
    if (!session.ok()) {
      std::cerr << "glass: started by an MPI launcher, but " << session.status().message() << "\n";
      return 2;
    }
    mpi = std::move(session).value();
    glass::cli::SetWorld(mpi.get());
  }
  try {
    const int code = Dispatch(std::vector<std::string>(argv + 1, argv + argc));
    glass::cli::SetWorld(nullptr);
    return code;
  } catch (const std::bad_alloc&) {
    std::cerr << "glass: out of memory\n";
  } catch (const std::exception& e) {
    std::cerr << "glass: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "glass: internal error (unknown exception)\n";
  }
  return 1;
}

namespace {

int Dispatch(std::vector<std::string> args) {
  if (args.empty()) {
    std::cerr << Usage();
    return 2;
  }
  if (args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    if (args.size() == 1) {
      std::cout << Usage();
      return 0;
    }
    const Command* c = Find(args[1]);
    if (!c) {
      std::cerr << "glass help: unknown command '" << args[1] << "'" << Suggestion(args[1]) << "\n";
      return 2;
    }
    std::cout << glass::cli::HelpText(c->spec());
    return args.size() == 2 ? 0 : 2;
  }
  const Command* c = Find(args[0]);
  if (!c) {
    std::cerr << "glass: unknown command '" << args[0] << "'" << Suggestion(args[0])
              << "; run 'glass help' for the list\n";
    return 2;
  }
  args.erase(args.begin());
  const std::string name = c->spec().name;
  if (glass::cli::World().size() > 1 && name != "augment" && name != "compare") {
    if (glass::cli::World().is_root())
      std::cerr << "glass " << name << " runs in one process; only augment and compare use MPI "
                << "ranks: start it without mpirun (or with -np 1)\n";
    return 2;
  }
  return c->run(args);
}

}  // namespace
