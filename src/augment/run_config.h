// The whole glass config: one section per layer ({"vae": …, "train": …, "augment": …}). Every
// command reads all sections, so a key unknown to every command is an error everywhere, and an
// augmentation run records its resolved config in OUT/config.json for --resume.
#pragma once

#include <string>

#include "augment/options.h"
#include "common/status.h"
#include "io/config.h"
#include "vae/options.h"

namespace glass {

struct RunConfig {
  VaeOptions vae;          // section "vae"
  TrainOptions train;      // section "train"
  AugmentOptions augment;  // section "augment"
};

// Reads the three sections of `root` (absent keys keep their defaults) and validates them; the
// caller checks for unread keys (CheckAllRead) once every section it knows was read.
Status ReadRunConfig(ConfigNode& root, RunConfig* config);
// ReadRunConfig for a file glass wrote itself (a run's config.json, a compare's compare.json),
// which lists every key its version knew: a key added since takes the value that version ran
// with, so an older run or compare resumes as it began (augment.orientations: keep, before
// session 17; augment.selection: mmr, before session 22).
Status ReadWrittenRunConfig(ConfigNode& root, RunConfig* config);
// The three sections into `root`.
void WriteRunConfig(const RunConfig& config, ConfigNode* root);
// Defaults overridden by the file at `path` (every key validated, unknown keys are errors).
Result<RunConfig> ReadRunConfigFile(const std::string& path);

}  // namespace glass
