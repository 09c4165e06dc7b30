// Minimal command-line parsing for the glass subcommands: positional arguments, `--key value`
// options and `--flag` switches; unknown options are errors.
#pragma once

#include <atomic>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "common/format.h"  // FormatDuration, used by every command
#include "common/status.h"
#include "io/dataset.h"

namespace glass::cli {

class Args {
 public:
  // `options`: names taking a value; `flags`: names without one (both without leading dashes).
  static Result<Args> Parse(const std::vector<std::string>& argv,
                            const std::set<std::string>& options,
                            const std::set<std::string>& flags);

  const std::vector<std::string>& positional() const { return positional_; }
  bool Has(const std::string& name) const;
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  // Typed getters: error names the option and the bad value.
  Result<double> GetDouble(const std::string& name, double fallback) const;
  Result<int> GetInt(const std::string& name, int fallback) const;
  // Error unless the option is present.
  Result<std::string> Require(const std::string& name) const;

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

// Prints "glass: <message>" to stderr; returns 2 for invalid arguments (usage), 1 otherwise.
int Fail(const Status& s);

// Meshes named by `path`: a mesh file, every mesh file of a folder, or the files a list file
// names (one per line), all of one topology.
Result<Dataset> Inputs(const std::string& path);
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

// "a/b/pose.obj" → "pose".
std::string Stem(const std::string& path);

}  // namespace glass::cli
