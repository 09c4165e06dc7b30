#include "cli/args.h"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cassert>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common/suggest.h"
#include "shapes/tentacle.h"

namespace glass::cli {

namespace {
MpiSession* mpi_session = nullptr;
}  // namespace

void SetWorld(MpiSession* session) { mpi_session = session; }
const Comm& World() { return mpi_session ? mpi_session->world() : SelfComm(); }

Status ApplyMpiTimeout(const Args& a) {
  if (!a.Has("mpi-timeout")) return Status::Ok();
  Result<double> t = a.GetDouble("mpi-timeout", 600);
  if (!t.ok()) return t.status();
  if (!(*t > 0)) return UsageError("--mpi-timeout must be > 0 seconds");
  if (mpi_session) mpi_session->set_timeout(*t);
  return Status::Ok();
}

Status AgreeOnSetup(const Status& rank0) {
  const Comm& world = World();
  if (world.size() == 1) return rank0;
  ByteWriter w;
  w.PutStatus(rank0);
  std::string bytes = w.Take();
  GLASS_RETURN_IF_ERROR(world.Broadcast(&bytes));
  ByteReader in(bytes);
  Status agreed;
  if (!in.GetStatus(&agreed)) return IoError("a bad message from rank 0");
  return agreed;
}

int Fail(const Status& s) {
  if (!World().is_root())
    return s.code() == StatusCode::kHelp ? 0 : s.code() == StatusCode::kUsage ? 2 : 1;
  if (s.code() == StatusCode::kHelp) {
    std::cout << s.message();
    return 0;
  }
  std::cerr << "glass: " << s.message() << "\n";
  return s.code() == StatusCode::kUsage ? 2 : 1;
}

std::string FlagName(std::string field) {
  for (char& c : field)
    if (c == '_') c = '-';
  return field;
}

CommandSpec& CommandSpec::Option(std::string name, std::string value, std::string help,
                                 std::string default_value) {
  assert(!value.empty() && !Find(name) && "an option needs a value placeholder and one name");
  options.push_back({std::move(name), std::move(value), std::move(help), std::move(default_value)});
  return *this;
}

CommandSpec& CommandSpec::Required(std::string name, std::string value, std::string help) {
  Option(std::move(name), std::move(value), std::move(help));
  options.back().required = true;
  return *this;
}

CommandSpec& CommandSpec::Switch(std::string name, std::string help) {
  assert(!Find(name) && "one declaration per option");
  options.push_back({std::move(name), "", std::move(help), ""});
  return *this;
}

const OptionSpec* CommandSpec::Find(const std::string& name) const {
  for (const OptionSpec& o : options)
    if (o.name == name) return &o;
  return nullptr;
}

void AddWeightsFlag(CommandSpec* spec) {
  spec->Option("weights", "cotan|cotan-raw|uniform|mean-value",
               "ARAP edge weights (cotan: clamped cotangent)", "cotan");
}

std::string Wrap(const std::string& text, size_t indent, size_t width) {
  std::string out, line;
  std::istringstream words(text);
  for (std::string w; words >> w;) {
    if (!line.empty() && indent + line.size() + 1 + w.size() > width) {
      out += line + "\n" + std::string(indent, ' ');
      line.clear();
    }
    line += (line.empty() ? "" : " ") + w;
  }
  return out + line;
}

namespace {

std::string Synopsis(const OptionSpec& o) {
  return "--" + o.name + (o.value.empty() ? "" : " " + o.value);
}

}  // namespace

std::string UsageText(const CommandSpec& spec) {
  std::vector<std::string> lines = spec.usages;
  if (lines.empty()) {
    std::string line = spec.positional;
    for (const OptionSpec& o : spec.options)
      if (o.required) line += (line.empty() ? "" : " ") + Synopsis(o);
    lines.push_back(line + (line.empty() ? "" : " ") + "[options]");
  }
  std::string text;
  for (size_t i = 0; i < lines.size(); ++i)
    text +=
        std::string(i == 0 ? "usage: " : "       ") + "glass " + spec.name + " " + lines[i] + "\n";
  return text;
}

std::string HelpText(const CommandSpec& spec) {
  std::string text = UsageText(spec) + "\n" + Wrap(spec.summary, 0, 100) + "\n\noptions:\n";
  size_t width = std::string("-h, --help").size();
  for (const OptionSpec& o : spec.options) width = std::max(width, Synopsis(o).size());
  width = std::min<size_t>(width, 34);
  auto row = [&](const std::string& left, const std::string& help) {
    std::string line = "  " + left;
    if (left.size() > width)
      line += "\n" + std::string(width + 2, ' ');
    else
      line += std::string(width - left.size(), ' ');
    return line + "  " + Wrap(help, width + 4, 100) + "\n";
  };
  for (const OptionSpec& o : spec.options) {
    std::string help = o.help;
    if (o.required) help += " (required)";
    if (!o.default_value.empty()) help += " [default " + o.default_value + "]";
    text += row(Synopsis(o), help);
  }
  text += row("-h, --help", "this help");
  if (!spec.notes.empty()) text += "\n" + spec.notes + (spec.notes.back() == '\n' ? "" : "\n");
  return text;
}

Result<Args> Args::Parse(const std::vector<std::string>& argv, const CommandSpec& spec) {
  Args a;
  a.command_ = spec.name;
  a.usage_ = UsageText(spec) + "run 'glass help " + spec.name + "' for every option";
  CLI::App app{spec.summary, "glass " + spec.name};
  app.set_help_flag("-h,--help");
  app.allow_extras(true);  // reported below, with a suggestion
  std::map<std::string, std::string> values;
  std::vector<std::pair<const OptionSpec*, CLI::Option*>> declared;
  for (const OptionSpec& o : spec.options) {
    CLI::Option* opt = o.value.empty() ? app.add_flag("--" + o.name)
                                       : app.add_option("--" + o.name, values[o.name]);
    if (!o.value.empty()) opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
    declared.emplace_back(&o, opt);
  }
  if (!spec.positional.empty()) app.add_option("positional", a.positional_);
  std::vector<std::string> reversed(argv.rbegin(), argv.rend());  // CLI11 pops from the back
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    return Status(StatusCode::kHelp, HelpText(spec));
  } catch (const CLI::ParseError& e) {
    return a.Usage(e.what());
  }
  for (const std::string& extra : app.remaining()) {
    if (extra.size() > 1 && extra[0] == '-') {
      std::string name = extra.substr(extra.find_first_not_of('-'));
      name = name.substr(0, name.find('='));
      std::vector<std::string> names;
      for (const OptionSpec& o : spec.options) names.push_back(o.name);
      return a.Usage("unknown option " + extra.substr(0, extra.find('=')) +
                     DidYouMean(name, names, "--"));
    }
    return a.Usage("unexpected argument '" + extra + "'" +
                   (spec.positional.empty() ? " (options are --name value)" : ""));
  }
  for (const auto& [o, opt] : declared) {
    if (opt->count() == 0) {
      if (o->required) return a.Usage("missing --" + o->name);
      continue;
    }
    if (o->value.empty())
      a.flags_.insert(o->name);
    else
      a.values_[o->name] = values[o->name];
  }
  return a;
}

Status Args::Usage(const std::string& message) const {
  return UsageError(command_ + ": " + message + "\n" + usage_);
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
  if (!ParseNumber(s, &v) || !std::isfinite(v))
    return UsageError(command_ + ": option --" + name + ": '" + s + "' is not a number");
  return v;
}

Result<int> Args::GetInt(const std::string& name, int fallback) const {
  auto it = values_.find(name);
  if (it == values_.end()) return fallback;
  int v;
  const std::string& s = it->second;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size())
    return UsageError(command_ + ": option --" + name + ": '" + s + "' is not an integer");
  return v;
}

Result<int> Args::GetInt(const std::string& name, int fallback, int min) const {
  Result<int> v = GetInt(name, fallback);
  if (v.ok() && *v < min)
    return UsageError(command_ + ": option --" + name + ": " + std::to_string(*v) + " is below " +
                      std::to_string(min));
  return v;
}

Result<double> Args::GetPositive(const std::string& name, double fallback) const {
  Result<double> v = GetDouble(name, fallback);
  if (v.ok() && !(*v > 0))
    return UsageError(command_ + ": option --" + name + ": " + Get(name) + " must be > 0");
  return v;
}

Result<std::string> Args::Require(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return Usage("missing --" + name);
  return it->second;
}

bool IsBuiltinDataset(const std::string& path) {
  return path.rfind("builtin:", 0) == 0 && !std::filesystem::exists(path);
}

Result<Dataset> Inputs(const std::string& path) {
  if (IsBuiltinDataset(path)) {
    if (path == "builtin:tentacle") return TentacleDataset();
    if (path == "builtin:tentacle-between") return TentacleBetweenDataset();
    return InvalidArgument(path +
                           ": no such file, and not a built-in dataset (builtin:tentacle, "
                           "builtin:tentacle-between)");
  }
  return LoadDataset(path);
}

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
