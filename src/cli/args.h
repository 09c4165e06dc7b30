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
  // A positional argument is a usage error unless `positional` (so `glass augment -h` never
  // starts a run).
  static Result<Args> Parse(const std::vector<std::string>& argv,
                            const std::set<std::string>& options,
                            const std::set<std::string>& flags, bool positional = false);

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

 private:
  std::vector<std::string> positional_;
  std::map<std::string, std::string> values_;
  std::set<std::string> flags_;
};

// Prints "glass: <message>" to stderr; returns 2 for a usage error (StatusCode::kUsage: the
// command line itself is wrong), 1 for every other failure (bad data included).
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
