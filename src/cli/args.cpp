#include "cli/args.h"

#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>

namespace glass::cli {

int Fail(const Status& s) {
  std::cerr << "glass: " << s.message() << "\n";
  return s.code() == StatusCode::kUsage ? 2 : 1;
}

Result<Args> Args::Parse(const std::vector<std::string>& argv, const std::set<std::string>& options,
                         const std::set<std::string>& flags, bool positional) {
  Args a;
  for (size_t k = 0; k < argv.size(); ++k) {
    const std::string& s = argv[k];
    if (s == "-h" || s == "--help")
      return UsageError(s + ": run `glass help` for every command and its options");
    if (s.size() > 2 && s.compare(0, 2, "--") == 0) {
      std::string name = s.substr(2), value;
      const size_t eq = name.find('=');
      const bool inline_value = eq != std::string::npos;
      if (inline_value) {
        value = name.substr(eq + 1);
        name.resize(eq);
      }
      if (flags.count(name) && !inline_value) {
        a.flags_.insert(name);
      } else if (options.count(name)) {
        if (!inline_value) {
          if (k + 1 >= argv.size()) return UsageError("option --" + name + " needs a value");
          value = argv[++k];
        }
        a.values_[name] = value;
      } else {
        return UsageError("unknown option --" + name);
      }
    } else if (positional) {
      a.positional_.push_back(s);
    } else {
      return UsageError("unexpected argument '" + s + "' (options are --name value)");
    }
  }
  return a;
}

bool Args::Has(const std::string& name) const {
  return values_.count(name) > 0 || flags_.count(name) > 0;
}

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

Result<double> Args::GetDouble(const std::string& name, double fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  double v;
  const std::string& s = it->second;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !std::isfinite(v))
    return UsageError("option --" + name + ": '" + s + "' is not a number");
  return v;
}

Result<int> Args::GetInt(const std::string& name, int fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  int v;
  const std::string& s = it->second;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    return UsageError("option --" + name + ": '" + s + "' is not an integer");
  return v;
}

Result<int> Args::GetInt(const std::string& name, int fallback, int min) const {
  Result<int> v = GetInt(name, fallback);
  if (v.ok() && *v < min)
    return UsageError("option --" + name + ": " + std::to_string(*v) + " is below " +
                      std::to_string(min));
  return v;
}

Result<double> Args::GetPositive(const std::string& name, double fallback) const {
  Result<double> v = GetDouble(name, fallback);
  if (v.ok() && !(*v > 0))
    return UsageError("option --" + name + ": " + Get(name) + " must be > 0");
  return v;
}

Result<std::string> Args::Require(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return UsageError("missing required option --" + name);
  return it->second;
}

Result<Dataset> Inputs(const std::string& path) { return LoadDataset(path); }

Status MakeDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return IoError(dir + ": cannot create folder (" + ec.message() + ")");
  return Status::Ok();
}

std::string Stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

namespace {
std::atomic<bool> g_stop{false};
extern "C" void OnStopSignal(int) { g_stop = true; }
}  // namespace

StopSignals::StopSignals() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
}
StopSignals::~StopSignals() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}
const std::atomic<bool>* StopSignals::flag() { return &g_stop; }

}  // namespace glass::cli
