// glass compare: the paper's Tables 1 and 2 and its ablations on one split, resumable.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/config.h"
#include "compare/compare.h"
#include "io/atomic_file.h"

namespace glass::cli {

namespace {

// The config file of a compare: the run sections plus "compare" and "hmc".
Status LoadCompareConfig(const std::string& path, RunConfig* run, CompareOptions* compare,
                         HmcOptions* hmc) {
  Result<ConfigNode> root = ConfigNode::ReadFile(path);
  if (!root.ok()) return root.status();
  GLASS_RETURN_IF_ERROR(ReadRunConfig(*root, run));
  Result<ConfigNode> c = root->Section("compare");
  if (!c.ok()) return c.status();
  GLASS_RETURN_IF_ERROR(ReadConfig(*c, compare));
  Result<ConfigNode> h = root->Section("hmc");
  if (!h.ok()) return h.status();
  GLASS_RETURN_IF_ERROR(ReadConfig(*h, hmc));
  return root->CheckAllRead();
}

int Tables(const Args& a) {
  if (a.positional().empty()) return Fail(a.Usage("--tables: name at least one compare folder"));
  Result<std::string> md = CompareTables(a.positional());
  if (!md.ok()) return Fail(md.status());
  std::printf("%s", md->c_str());
  if (a.Has("md"))
    if (Status s = WriteFileAtomic(a.Get("md"), *md); !s.ok()) return Fail(s);
  return 0;
}

}  // namespace

CommandSpec CompareSpec() {
  CommandSpec spec;
  spec.name = "compare";
  spec.summary =
      "every method of the paper's Tables 1-2 and its ablations on one split: trains, evaluates, "
      "writes OUT/tables.md and OUT/metrics.csv; resumable";
  spec.positional = "DIR…";
  spec.usages = {"--data LANDMARKS --holdout DIR --out DIR [--methods M,M,…] [options]",
                 "--out DIR --resume", "--tables DIR [DIR …] [--md FILE]"};
  spec.Option("data", "LANDMARKS", "the split's landmark poses (folder, list or file)");
  spec.Option("holdout", "DIR", "the held-out true poses the metrics are measured on");
  spec.Option("out", "DIR", "the compare folder");
  spec.Switch("resume", "continue the compare in --out at its first unfinished method");
  spec.Switch("force", "replace an existing compare folder (never one that is not a compare)");
  spec.Switch("tables", "print the tables of the compare folders given as arguments");
  spec.Option("md", "FILE", "with --tables: also write them to FILE");
  spec.Fields(CompareOptions{});
  AddRunFlags(&spec);
  spec.notes =
      "Methods: landmarks, holdout, vanilla, interp, interp-energy, limp, deep-mcmc, arap-interp,\n"
      "glass, deform, perturb, deform-perturb, perturb-project (landmarks and holdout: those sets\n"
      "themselves as the generated set, the references). Train and augment flags as for glass\n"
      "augment, except --samples: here the decodes per VAE method (GLASS's candidates per seed\n"
      "are the config file's augment.samples). Ctrl-C stops cleanly (exit 130).";
  return spec;
}

int RunCompare(const std::vector<std::string>& argv) {
  const CommandSpec spec = CompareSpec();
  // Positional arguments only after --tables (the folders), checked below.
  Result<Args> a = Args::Parse(argv, spec);
  if (!a.ok()) return Fail(a.status());
  if (a->Has("tables")) return Tables(*a);
  if (!a->positional().empty())
    return Fail(a->Usage("unexpected argument '" + a->positional()[0] + "'"));
  if (!a->Has("out")) return Fail(a->Usage("missing --out"));
  const std::string out = a->Get("out");

  if (Status s = ApplyMpiTimeout(*a); !s.ok()) return Fail(s);
  // Rank 0 alone creates the compare; the others learn how that went.
  auto prepare = [&]() -> Status {
    if (a->Has("resume")) {
      if (a->Has("force")) return (a->Usage("--resume and --force exclude each other"));
      for (const OptionSpec& o : spec.options)
        if (o.name != "out" && o.name != "resume" && o.name != "mpi-timeout" && a->Has(o.name))
          return (a->Usage("--resume continues the compare with the settings in " + out +
                           "/compare.json; only --out may be given (not --" + o.name + ")"));
      if (!IsCompare(out)) return (InvalidArgument(out + " holds no glass compare to resume"));
    } else {
      for (const char* req : {"data", "holdout"})
        if (!a->Has(req)) return (a->Usage(std::string("missing --") + req));
      RunConfig config;
      CompareOptions compare;
      HmcOptions hmc;
      if (a->Has("config"))
        if (Status s = LoadCompareConfig(a->Get("config"), &config, &compare, &hmc); !s.ok())
          return (s);
      if (Status s = ApplyTrainFlags(*a, &config); !s.ok()) return (s);
      // --samples is the compare's (decodes per VAE method); GLASS's candidates per seed,
      // augment.samples, come from the config file. --target, --vertices and --threads mean the
      // same in both and set both.
      FlagReader reader{*a, Status::Ok(), {"samples"}};
      config.augment.VisitFields(reader);
      reader.skip.clear();
      compare.VisitFields(reader);
      if (!reader.status.ok()) return (reader.status);
      // The file's values were checked when it was read: what fails now came from a flag.
      for (const Status& s : {config.augment.Validate(), compare.Validate()})
        if (!s.ok()) return (UsageError(s.message()));
      Result<Dataset> landmarks = Inputs(a->Get("data"));
      if (!landmarks.ok()) return (landmarks.status());
      Result<Dataset> holdout = Inputs(a->Get("holdout"));
      if (!holdout.ok()) return (holdout.status());
      for (const Dataset* d : {&*landmarks, &*holdout})
        for (const std::string& w : d->warnings)
          std::cerr << "glass compare: warning: " << w << "\n";
      std::cerr << "glass compare: " << landmarks->num_poses() << " landmarks from "
                << a->Get("data") << ", " << holdout->num_poses() << " holdout shapes from "
                << a->Get("holdout") << " -> " << out << "\n";
      if (Status s = CreateCompare(out, *landmarks, a->Get("data"), *holdout, a->Get("holdout"),
                                   config, hmc, compare, a->Has("force"));
          !s.ok())
        return (s);
    }
    return Status::Ok();
  };
  if (Status s = AgreeOnSetup(World().is_root() ? prepare() : Status::Ok()); !s.ok())
    return Fail(s);

  CompareCallbacks cb;
  cb.on_message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  const StopSignals signals;  // Ctrl-C stops cleanly from here on
  cb.stop = StopSignals::flag();
  cb.comm = &World();
  Result<CompareSummary> r = glass::RunCompare(out, cb);
  if (!r.ok()) return Fail(r.status());
  if (!World().is_root()) return 0;
  if (r->interrupted) {
    std::fprintf(stderr,
                 "glass compare: stopped with %d of %d methods done; continue with: glass compare "
                 "--out %s --resume\n",
                 r->done, r->methods, out.c_str());
    return 130;
  }
  Result<std::string> md = CompareTables({out});
  if (md.ok()) std::printf("%s", md->c_str());
  std::printf("%d methods done; tables in %s/tables.md, metrics in %s/metrics.csv\n", r->done,
              out.c_str(), out.c_str());
  return 0;
}

}  // namespace glass::cli
