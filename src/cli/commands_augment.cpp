// glass augment: the GLASS augmentation loop (paper Algorithm 1, Sec. 3.3) as a resumable run.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "augment/run.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/config.h"
#include "common/limits.h"
#include "shapes/tentacle.h"

namespace glass::cli {

namespace {

// Defaults for the built-in dataset: a run of a few minutes on 2 cores. Target and chains from
// scripts/sweep_tentacle.sh (README, "Augmentation"): the landmarks lie 20 steps apart, and 1000
// shapes in chains of 8 cover the poses between them 29% better than the landmarks alone
// (200 shapes, c = 1: 19%) in 1.6 min; 2000 shapes (33%) take twice as long.
GlassConfig BuiltinPreset() {
  GlassConfig c;
  c.augment.target = 1000;
  c.augment.chain_steps = 8;
  c.augment.max_rounds = 60;  // about c·log(T/L)/log(1 + c) = 19 rounds at c = 8
  c.augment.first_epochs = 400;
  c.augment.max_round_steps = 200;
  // Its poses share one fixed base, so a turn onto another landmark moves the base: measured,
  // turned shapes cover the poses between the landmarks 14% better than the landmarks alone,
  // kept ones 29% (README, "Orientations").
  c.augment.orientations = OrientationMode::kKeep;
  // MMR as in the sweep above: the farthest candidate against the growing set covered the poses
  // between 27.9% below the landmarks against 29.0% (seed 0), in more time (README, "Candidate
  // selection").
  c.augment.selection = CandidateSelection::kMmr;
  return c;
}

}  // namespace

CommandSpec AugmentSpec() {
  CommandSpec spec;
  spec.name = "augment";
  spec.summary =
      "GLASS augmentation (paper Algorithm 1): grows the poses of --data into --target shapes in "
      "OUT/shapes with a manifest; resumable";
  spec.usages = {"[--data DIR|LIST] [--out DIR] [--target N] [options]",
                 "--out DIR --resume [--threads T] [--high-res] [--target N]"};
  spec.Option("data", "DIR|LIST", "the landmark poses: a folder, a mesh list or one file",
              "the built-in tentacle");
  spec.Option("out", "DIR", "the run folder", "out/augment");
  spec.Switch("resume",
              "continue the run in --out with its own settings (config.json); with --target N, "
              "grow it (a finished one too) to N shapes, the same set as a run started with N");
  spec.Switch("force", "replace an existing run folder (never a folder that is not a run)");
  AddRunFlags(&spec);
  spec.notes =
      "Every key of the config's augment section is a flag (above); the built-in data defaults\n"
      "to --target 1000 --chain-steps 8 --max-rounds 60 --first-epochs 400 --max-round-steps 200\n"
      "--orientations keep.\n"
      "Ctrl-C stops cleanly (exit 130).";
  return spec;
}

int RunAugment(const std::vector<std::string>& argv) {
  const CommandSpec spec = AugmentSpec();
  Result<Args> a = Args::Parse(argv, spec);
  if (!a.ok()) return Fail(a.status());
  const std::string out = a->Get("out", "out/augment");

  if (Status s = ApplyMpiTimeout(*a); !s.ok()) return Fail(s);
  // Checked before the run is touched (a --resume --target grows it first).
  int threads = -1;
  if (a->Has("threads")) {
    Result<int> t = a->GetInt("threads", 0);
    if (!t.ok()) return Fail(t.status());
    if (Status s = CheckThreadCount("--threads", *t); !s.ok()) return Fail(UsageError(s.message()));
    threads = *t;
  }
  // Rank 0 alone creates or edits the run; the others learn how that went.
  auto prepare = [&]() -> Status {
    if (a->Has("resume")) {
      for (const OptionSpec& o : spec.options)
        if (o.name != "out" && o.name != "threads" && o.name != "high-res" && o.name != "resume" &&
            o.name != "target" && o.name != "mpi-timeout" && a->Has(o.name))
          return (a->Usage("--resume continues the run with the settings in " + out +
                           "/config.json; only --out, --threads, --high-res, --target and "
                           "--mpi-timeout may be given (not --" +
                           o.name + ")"));
      if (!IsAugmentRun(out))
        return (InvalidArgument(out + " holds no glass augment run to resume"));
      if (a->Has("high-res"))
        if (Status s = RequestHighResTransfer(out); !s.ok()) return (s);
      if (a->Has("target")) {
        Result<int> target = a->GetInt("target", 0, 1);
        if (!target.ok()) return (target.status());
        if (Status s = GrowAugmentRun(out, *target); !s.ok()) return (s);
      }
    } else {
      const bool builtin = !a->Has("data");
      Result<GlassConfig> c = LoadGlassConfig(*a, builtin ? BuiltinPreset() : GlassConfig{});
      if (!c.ok()) return (c.status());
      if (Status s = ApplyTrainFlags(*a, &*c); !s.ok()) return (s);
      FlagReader reader{*a, Status::Ok()};
      c->augment.VisitFields(reader);
      if (!reader.status.ok()) return (reader.status);
      // The file's values were checked when it was read: what fails now came from a flag.
      if (Status s = c->augment.Validate(); !s.ok()) return (UsageError(s.message()));
      Result<Dataset> data = builtin ? Result<Dataset>(TentacleDataset()) : Inputs(a->Get("data"));
      if (!data.ok()) return (data.status());
      for (const std::string& w : data->warnings)
        std::cerr << "glass augment: warning: " << w << "\n";
      // A landmark given twice (a copied file) adds nothing but weight in the training.
      for (int i = 0; i < data->num_poses(); ++i)
        for (int j = i + 1; j < data->num_poses(); ++j)
          if (data->poses[i] == data->poses[j])
            std::cerr << "glass augment: warning: landmarks " << data->files[i] << " and "
                      << data->files[j] << " are the same pose (a copy adds nothing new)\n";
      const std::string source = builtin ? "builtin:tentacle" : a->Get("data");
      std::cerr << "glass augment: " << data->num_poses() << " landmarks of "
                << data->num_vertices() << " vertices from " << source << " -> " << out
                << " (target " << c->augment.target << ")\n";
      if (Status s = CreateAugmentRun(out, *data, source, *c, a->Has("force")); !s.ok()) return (s);
    }
    return Status::Ok();
  };
  if (Status s = AgreeOnSetup(World().is_root() ? prepare() : Status::Ok()); !s.ok())
    return Fail(s);

  AugmentCallbacks cb;
  cb.on_message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const StopSignals signals;  // Ctrl-C stops cleanly from here on
  cb.stop = StopSignals::flag();
  if (!World().is_root()) cb.on_message = nullptr;
  Result<AugmentSummary> r = RunAugmentation(out, cb, threads, &World());
  if (!r.ok()) return Fail(r.status());
  if (!World().is_root()) return 0;
  if (r->interrupted) {
    std::fprintf(
        stderr,
        "glass augment: stopped with %d shapes; continue with: glass augment --out %s --resume\n",
        r->shapes, out.c_str());
    return 130;
  }
  std::printf("%d shapes (%d landmark%s + %d generated) in %s/shapes, manifest %s/manifest.csv%s\n",
              r->shapes, r->landmarks, r->landmarks == 1 ? "" : "s", r->shapes - r->landmarks,
              out.c_str(), out.c_str(),
              r->reached_target ? "" : " — below the target: augment.max_rounds reached");
  return 0;
}

}  // namespace glass::cli
