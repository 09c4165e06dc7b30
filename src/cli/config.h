// The glass config file as the commands see it: every section any command reads, so that each
// command validates the whole file (a key unknown to every command is an error everywhere).
// Command-line flags override config values.
#pragma once

#include <string>

#include "cli/args.h"
#include "io/config.h"
#include "vae/options.h"

namespace glass::cli {

struct GlassConfig {
  VaeOptions vae;      // section "vae"
  TrainOptions train;  // section "train"
};

// Defaults, overridden by --config FILE when given. Errors name the file and key.
Result<GlassConfig> LoadGlassConfig(const Args& args);
// The resolved config as JSON (every section, every key).
std::string DumpGlassConfig(const GlassConfig& config);

// Applies the flags shared by the VAE commands (--epochs --latent --sigma --architecture --batch
// --lr --seed --threads --device --patience --energy-samples) on top of the config; then
// validates.
Status ApplyTrainFlags(const Args& args, GlassConfig* config);

}  // namespace glass::cli
