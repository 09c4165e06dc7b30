// glass augment: the GLASS augmentation loop (paper Algorithm 1, Sec. 3.3) as a resumable run.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "augment/run.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/config.h"
#include "shapes/tentacle.h"

namespace glass::cli {

namespace {

const char* kUsage =
    "usage: glass augment [--data DIR] [--out DIR] [--target N] [--vertices N] [--config FILE]\n"
    "                     [--resume] [--force] [--seed S] [--threads T] [--high-res] [...]\n"
    "       every key of the config's augment section is also a flag (--delta, --samples, …)";

// Defaults for the built-in dataset: a run of a few minutes on 2 cores (README).
GlassConfig BuiltinPreset() {
  GlassConfig c;
  c.augment.target = 200;
  c.augment.first_epochs = 400;
  c.augment.max_round_steps = 200;
  return c;
}

}  // namespace

int RunAugment(const std::vector<std::string>& argv) {
  OptionFlags names;
  AugmentOptions defaults;
  defaults.VisitFields(names);
  std::set<std::string> options = names.options, flags = names.flags;
  for (const char* o : {"data", "out", "config", "epochs", "latent", "sigma", "architecture",
                        "batch", "lr", "patience", "energy-samples", "energy-probes", "device"})
    options.insert(o);
  for (const char* f : {"resume", "force"}) flags.insert(f);
  Result<Args> a = Args::Parse(argv, options, flags);
  if (!a.ok()) return Fail(Status(a.status().code(), a.status().message() + "\n" + kUsage));
  const std::string out = a->Get("out", "out/augment");

  if (a->Has("resume")) {
    for (const std::string& o : options)
      if (o != "out" && o != "threads" && a->Has(o))
        return Fail(UsageError("--resume continues the run with the settings in " + out +
                               "/config.json; only --out, --threads and --high-res may be "
                               "given (not --" +
                               o + ")"));
    for (const std::string& f : flags)
      if (f != "resume" && f != "high-res" && a->Has(f))
        return Fail(UsageError("--resume continues the run with the settings in " + out +
                               "/config.json; --" + f + " cannot be given with it"));
    if (!IsAugmentRun(out))
      return Fail(InvalidArgument(out + " holds no glass augment run to resume"));
    if (a->Has("high-res"))
      if (Status s = RequestHighResTransfer(out); !s.ok()) return Fail(s);
  } else {
    const bool builtin = !a->Has("data");
    Result<GlassConfig> c = LoadGlassConfig(*a, builtin ? BuiltinPreset() : GlassConfig{});
    if (!c.ok()) return Fail(c.status());
    if (Status s = ApplyTrainFlags(*a, &*c); !s.ok()) return Fail(s);
    FlagReader reader{*a, Status::Ok()};
    c->augment.VisitFields(reader);
    if (!reader.status.ok()) return Fail(reader.status);
    // The file's values were checked when it was read: what fails now came from a flag.
    if (Status s = c->augment.Validate(); !s.ok()) return Fail(UsageError(s.message()));
    Result<Dataset> data = builtin ? Result<Dataset>(TentacleDataset()) : Inputs(a->Get("data"));
    if (!data.ok()) return Fail(data.status());
    for (const std::string& w : data->warnings)
      std::cerr << "glass augment: warning: " << w << "\n";
    const std::string source = builtin ? "builtin:tentacle" : a->Get("data");
    std::cerr << "glass augment: " << data->num_poses() << " landmarks of " << data->num_vertices()
              << " vertices from " << source << " -> " << out << " (target " << c->augment.target
              << ")\n";
    if (Status s = CreateAugmentRun(out, *data, source, *c, a->Has("force")); !s.ok())
      return Fail(s);
  }

  int threads = -1;
  if (a->Has("threads")) {
    Result<int> t = a->GetInt("threads", 0);
    if (!t.ok()) return Fail(t.status());
    if (*t < 0) return Fail(UsageError("--threads must be >= 0"));
    threads = *t;
  }
  AugmentCallbacks cb;
  cb.on_message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const StopSignals signals;  // Ctrl-C stops cleanly from here on
  cb.stop = StopSignals::flag();
  Result<AugmentSummary> r = RunAugmentation(out, cb, threads);
  if (!r.ok()) return Fail(r.status());
  if (r->interrupted) {
    std::fprintf(
        stderr,
        "glass augment: stopped with %d shapes; continue with: glass augment --out %s --resume\n",
        r->shapes, out.c_str());
    return 130;
  }
  std::printf("%d shapes (%d landmarks + %d generated) in %s/shapes, manifest %s/manifest.csv%s\n",
              r->shapes, r->landmarks, r->shapes - r->landmarks, out.c_str(), out.c_str(),
              r->reached_target ? "" : " — below the target: augment.max_rounds reached");
  return 0;
}

}  // namespace glass::cli
