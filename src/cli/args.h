// The glass subcommands' command lines: each command declares its options once (CommandSpec);
// CLI11 parses them and the declaration gives --help.
#pragma once

#include <atomic>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/comm.h"
#include "common/format.h"  // FormatDuration, used by every command
#include "common/status.h"
#include "io/dataset.h"

namespace glass::cli {

// One option of a command as its --help lists it.
struct OptionSpec {
  std::string name;           // without the dashes: "out" is --out
  std::string value;          // placeholder of its value ("DIR"); empty for a switch
  std::string help;           // one line
  std::string default_value;  // shown in --help; empty = none shown
  bool required = false;      // a usage error when absent
};

// A command's interface, declared once: the parser (CLI11), `glass CMD --help`, `glass help` and
// the README test all read it.
struct CommandSpec {
  std::string name;        // "augment"
  std::string summary;     // one line, for `glass help`
  std::string positional;  // placeholder of the positional arguments ("REST DEFORMED"); "" = none
  std::vector<std::string> usages;  // synopsis lines after "glass NAME" (default: from the options)
  std::string notes;                // text after the option list (conventions, examples)
  std::vector<OptionSpec> options;

  CommandSpec& Option(std::string name, std::string value, std::string help,
                      std::string default_value = "");
  CommandSpec& Required(std::string name, std::string value, std::string help);
  CommandSpec& Switch(std::string name, std::string help);
  // One flag per field of an options struct (see FieldSpecs in cli/config.h).
  template <class O>
  CommandSpec& Fields(O defaults);
  const OptionSpec* Find(const std::string& name) const;
};

// --weights W, shared by the solver commands.
void AddWeightsFlag(CommandSpec* spec);

// `glass NAME --help`: usage lines, summary, every option with its value, default and help, notes.
std::string HelpText(const CommandSpec& spec);
// `text` re-flowed to lines of at most `width` characters, every line after the first indented
// by `indent` spaces.
std::string Wrap(const std::string& text, size_t indent, size_t width);
// The usage lines alone (for usage errors).
std::string UsageText(const CommandSpec& spec);

// Field "max_rounds" of an options struct is the flag --max-rounds.
std::string FlagName(std::string field);

class Args {
 public:
  // Parses argv (the arguments after the command name) against `spec` with CLI11: unknown
  // options (with a "did you mean"), stray positionals (unless spec.positional), a missing value
  // or a missing required option are usage errors naming the command; -h/--help gives a Status
  // with code kHelp whose message is HelpText(spec) (Fail prints it on stdout, exit 0). An
  // option given twice keeps its last value.
  static Result<Args> Parse(const std::vector<std::string>& argv, const CommandSpec& spec);

  const std::vector<std::string>& positional() const { return positional_; }
  bool Has(const std::string& name) const;
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  // Typed getters: error names the option and the bad value.
  Result<double> GetDouble(const std::string& name, double fallback) const;
  Result<int> GetInt(const std::string& name, int fallback) const;
  // The same, with a usage error below `min` (or, for doubles, unless > 0).
  Result<int> GetInt(const std::string& name, int fallback, int min) const;
  Result<double> GetPositive(const std::string& name, double fallback) const;
  // Error unless the option is present.
  Result<std::string> Require(const std::string& name) const;
  // A usage error "CMD: MESSAGE" followed by the command's usage lines.
  Status Usage(const std::string& message) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
  std::string command_, usage_;
};

// Prints "glass: <message>" to stderr; returns 2 for a usage error (StatusCode::kUsage: the
// command line itself is wrong), 1 for every other failure (bad data included). A kHelp status
// (Args::Parse on --help) prints its message on stdout and returns 0.
// Only rank 0 of an MPI job prints (the others fail the same way, or follow rank 0).
int Fail(const Status& s);

// The MPI job this process belongs to (main's to set; SelfComm() when not under mpirun).
void SetWorld(MpiSession* session);
const Comm& World();
// --mpi-timeout S (when given and under MPI): the longest wait of a collective.
Status ApplyMpiTimeout(const Args& a);
// Rank 0's preparation result (creating or editing a run) for every rank: rank 0 passes its
// own, the others receive it (their argument is ignored), so no rank starts on a failed setup.
Status AgreeOnSetup(const Status& rank0);

// Meshes named by `path`: a mesh file, every mesh file of a folder, or the files a list file
// names (one per line), all of one topology; or a generated dataset, "builtin:tentacle" (the
// default landmarks) or "builtin:tentacle-between" (30 poses between them), unless a file of
// that name exists.
Result<Dataset> Inputs(const std::string& path);
// Whether Inputs reads `path` as a generated dataset: "builtin:…" and no file of that name.
bool IsBuiltinDataset(const std::string& path);
// Creates `dir` and its parents; error names the folder.
Status MakeDir(const std::string& dir);
// Ctrl-C / SIGTERM for long commands: while a StopSignals object lives, either signal raises
// flag() (polled by training and runs) instead of killing the process.
class StopSignals {
 public:
  StopSignals();
  ~StopSignals();  // restores the default handlers
  static const std::atomic<bool>* flag();
};

// A flag's value as the library parsed it (e.g. WeightTypeFromName): an unknown name is a usage
// error (exit 2), not a data error.
template <typename T>
Result<T> FlagValue(Result<T> r) {
  if (!r.ok()) return UsageError(r.status().message());
  return r;
}

// "a/b/pose.obj" → "pose".
std::string Stem(const std::string& path);

}  // namespace glass::cli
