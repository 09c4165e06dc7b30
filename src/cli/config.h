// The glass config file as the commands see it: every section any command reads (RunConfig), so
// that each command validates the whole file (a key unknown to every command is an error
// everywhere). Command-line flags override config values.
#pragma once

#include <cstdint>
#include <set>
#include <string>

#include "augment/run_config.h"
#include "cli/args.h"
#include "io/config.h"

namespace glass::cli {

using GlassConfig = RunConfig;

// `base` (defaults unless given), overridden by --config FILE when given. Errors name the file
// and key.
Result<GlassConfig> LoadGlassConfig(const Args& args, const GlassConfig& base = {});
// The resolved config as JSON (every section, every key).
std::string DumpGlassConfig(const GlassConfig& config);

// Applies the flags shared by the VAE commands (--epochs --latent --sigma --architecture --batch
// --lr --seed --threads --device --patience --energy-samples --energy-probes) on top of the config; then
// validates.
Status ApplyTrainFlags(const Args& args, GlassConfig* config);

// One flag per field of an options struct: field "max_rounds" is --max-rounds VALUE; a bool field
// "high_res" is the switch --high-res and its negation --no-high-res.
struct OptionFlags {
  std::set<std::string> options, flags;
  template <typename T>
  void Field(const char* name, T&, const char*) {
    options.insert(FlagName(name));
  }
  void Field(const char* name, bool&, const char*) {
    flags.insert(FlagName(name));
    flags.insert("no-" + FlagName(name));
  }
  template <typename E>
  void Enum(const char* name, E&, const EnumNames<E>&, const char*) {
    options.insert(FlagName(name));
  }
  static std::string FlagName(std::string name) {
    for (char& c : name)
      if (c == '_') c = '-';
    return name;
  }
};

// Reads the flags OptionFlags names into the struct's fields (ints, doubles, strings, bools).
struct FlagReader {
  const Args& args;
  Status status;
  template <typename T>
  void Field(const char* name, T& member, const char*) {
    const std::string flag = OptionFlags::FlagName(name);
    if (!status.ok() || !args.Has(flag)) return;
    if constexpr (std::is_same_v<T, bool>) {
      member = true;
    } else if constexpr (std::is_same_v<T, std::string>) {
      member = args.Get(flag);
    } else if constexpr (std::is_floating_point_v<T>) {
      Result<double> v = args.GetDouble(flag, 0);
      if (!v.ok())
        status = v.status();
      else
        member = *v;
    } else {
      Result<int> v = args.GetInt(flag, 0);
      if (!v.ok())
        status = v.status();
      else
        member = static_cast<T>(*v);
    }
  }
  void Field(const char* name, bool& member, const char* c) {
    if (status.ok() && args.Has("no-" + OptionFlags::FlagName(name))) member = false;
    Field<bool>(name, member, c);
  }
  template <typename E>
  void Enum(const char* name, E& member, const EnumNames<E>& names, const char*) {
    const std::string flag = OptionFlags::FlagName(name);
    if (!status.ok() || !args.Has(flag)) return;
    std::string valid;
    if (FindEnum(args.Get(flag), names, &member, &valid)) return;
    status = InvalidArgument("--" + flag + " '" + args.Get(flag) + "': use " + valid);
  }
};

}  // namespace glass::cli
