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
// --lr --seed --threads --device --patience --energy-samples --energy-probes) on top of the config;
// then validates.
Status ApplyTrainFlags(const Args& args, GlassConfig* config);

// --config FILE and --device: every command that builds or loads a model.
void AddConfigFlags(CommandSpec* spec);
// The training flags ApplyTrainFlags reads (--epochs --latent --sigma --architecture --batch
// --lr --patience --energy-samples --energy-probes), their defaults from `c`.
void AddTrainFlags(const GlassConfig& c, CommandSpec* spec);
// The flags of a GLASS run (glass augment, glass compare): --config, --device, the training
// flags and every key of the augment section, with the defaults of GlassConfig{}.
void AddRunFlags(CommandSpec* spec);

// Declares one flag per field of an options struct, its comment as the help and its default
// shown: field "max_rounds" is --max-rounds VALUE; a bool field "high_res" is the switch
// --high-res and its negation --no-high-res; an enum lists its names. A name the spec already
// declares is skipped (compare's --target sets compare.target and augment.target alike).
struct FieldSpecs {
  CommandSpec* spec;
  template <typename T>
  void Field(const char* name, T& member, const char* help) {
    if (spec->Find(FlagName(name))) return;
    std::string value = "X", shown;
    if constexpr (std::is_same_v<T, std::string>) {
      value = "S";
      shown = member;
    } else if constexpr (std::is_floating_point_v<T>) {
      shown = FormatNumber(member);
    } else {
      value = "N";
      shown = std::to_string(member);
    }
    spec->Option(FlagName(name), value, help, shown);
  }
  void Field(const char* name, bool& member, const char* help) {
    if (spec->Find(FlagName(name))) return;
    spec->Switch(FlagName(name), std::string(help) + (member ? " [default on]" : ""));
    spec->Switch("no-" + FlagName(name),
                 "turn --" + FlagName(name) + " off" + (member ? "" : " [default off]"));
  }
  template <typename E>
  void Enum(const char* name, E& member, const EnumNames<E>& names, const char* help) {
    if (spec->Find(FlagName(name))) return;
    std::string value, shown;
    for (const auto& [n, e] : names) {
      value += std::string(value.empty() ? "" : "|") + n;
      if (e == member && shown.empty()) shown = n;
    }
    spec->Option(FlagName(name), value, help, shown);
  }
};

// Reads the flags FieldSpecs declares into the struct's fields (ints, doubles, strings, bools).
// A flag is read into every struct visited that has the field, except the fields in `skip`: a
// name two structs use with different meanings belongs to the one that declared its flag.
struct FlagReader {
  const Args& args;
  Status status;
  std::set<std::string> skip = {};  // field names left alone
  template <typename T>
  void Field(const char* name, T& member, const char*) {
    const std::string flag = FlagName(name);
    if (!status.ok() || skip.count(name) || !args.Has(flag)) return;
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
    if (skip.count(name)) return;
    if (status.ok() && args.Has("no-" + FlagName(name))) member = false;
    Field<bool>(name, member, c);
  }
  template <typename E>
  void Enum(const char* name, E& member, const EnumNames<E>& names, const char*) {
    const std::string flag = FlagName(name);
    if (!status.ok() || skip.count(name) || !args.Has(flag)) return;
    std::string valid;
    if (FindEnum(args.Get(flag), names, &member, &valid)) return;
    status = InvalidArgument("--" + flag + " '" + args.Get(flag) + "': use " + valid);
  }
};

template <class O>
CommandSpec& CommandSpec::Fields(O defaults) {
  FieldSpecs v{this};
  defaults.VisitFields(v);
  return *this;
}

}  // namespace glass::cli
