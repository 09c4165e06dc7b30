// glass: GLASS shape augmentation on exact ARAP solvers. Dispatches to the subcommands.
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "common/process.h"

namespace {

const char* kUsage = R"(glass — augment a handful of poses of one mesh into many plausible poses

usage: glass <command> [options]

commands:
  augment [--data DIR] [--out DIR] [--target N] [--vertices N] [--config FILE] [--resume]
          [--force] [--seed S] [--threads T] [--high-res] [--<augment key> VALUE ...]
                                        GLASS augmentation (paper Algorithm 1): grows the poses of
                                        DIR (default: the built-in tentacle) into N shapes in DIR/shapes
                                        with a manifest; resumable (--resume), see README
  eval --generated RUN|DIR|MODEL --holdout DIR [--landmarks DIR] [--map MAP] [--samples 2000]
       [--scale 0.1] [--sequence DIR --keyframes I,J,...] [--out metrics.json]
                                        the paper's metrics: coverage of the holdout, generation
                                        smoothness; with a model and landmarks, interpolation and
                                        extrapolation scores; keyframe-sequence errors
  baseline --method interp|interp-energy|arap-interp --data DIR --count N --out DIR
                                        a baseline training set: the landmarks and N interpolants
                                        (linear, energy-minimised, ARAP interpolation)
  compare --data LANDMARKS --holdout DIR --out DIR [--methods M,...] [--target N] [--resume]
          [--force] [--augmented-steps S] [--limp-weight W] [--name LABEL] [...]
                                        every method of the paper's Tables 1-2 and ablations on one
                                        split: tables.md, metrics.csv; resumable (see README)
  compare --tables DIR [DIR ...] [--md FILE]
                                        those tables over several compare folders
  energy REST DEFORMED [--weights W] [--convention glass|paper]
                                        print "energy <E> relative <E_rel>" of DEFORMED w.r.t. REST;
                                        paper: the authors' mean mean-value energy beside E_rel
  deform --mesh M [--fixed IDX] --moved IDX --to POS --out OUT
         [--solver newton|local-global] [--stop gradient|change] [--tol T] [--max-iters N]
         [--weights W] [--init MESH]
                                        constrained ARAP deformation
  solvers --mesh M [--fixed IDX] --moved IDX --to POS [--init MESH] [--tol 1e-8]
          [--max-iters N] [--no-ceres]
  solvers --rest W --candidate WSTAR [--tol 1e-5] [--reject 1e-3]
          (both: [--threads T] [--no-hessian] [--json])
                                        every solver on a deformation (as deform) or every
                                        projection solver on a pair (as project): energy, gap to
                                        the best, exact gradient, Hessian eigenvalues, iterations,
                                        time, threads
  project --rest W --input WSTAR --out OUT [--solver local-global|newton|ceres] [--tol 1e-5]
          [--reject 1e-3] [--weights W]
                                        nearest shape to WSTAR with relative energy <= tol w.r.t. W;
                                        WSTAR may be a folder (W: one file, or a folder paired by name)
  decimate --data DIR --vertices N --out DIR [--max-normal-deviation DEG] [--triangulate]
                                        decimate the first pose keeping a vertex subset; writes every
                                        pose at low resolution and map.txt (low vertex -> original)
  transfer --rest HIGHREST --map MAP --input LOWDIR_OR_FILE --out DIR [--tol T] [--max-iters N]
                                        carry low-res shapes back to the high-res mesh
  train --data DIR --out MODEL [--config FILE] [--epochs N] [--latent K] [--sigma S]
        [--architecture flat|point-mlp] [--batch B] [--lr LR] [--patience P]
        [--energy-samples M] [--energy-probes P] [--seed S] [--init MODEL]
                                        train the VAE (reconstruction + batch Gaussian + sigma*ARAPReg);
                                        progress per epoch; Ctrl-C stops after saving the last epoch
  sample --model MODEL --count N --out DIR [--seed S] [--scale 1] [--format obj|ply|off]
                                        decode z ~ N(0, scale^2 I); writes meshes and codes.csv
  interpolate --model MODEL --from A --to B --frames N --out DIR [--format F]
                                        decode the latent segment between the codes of meshes A and B
  encode --model MODEL --data DIR --out codes.csv
                                        code means of every mesh in DIR (or one file)
  demo [--out DIR]                      the bent-tube problem with every solver (as glass solvers;
                                        default out/demo)
  help                                  this text

VAE commands also take --config FILE (JSON, sections "vae" and "train"; unknown keys are
errors), --device cpu|cuda and --threads T (0 = all cores).
W: cotan (clamped, default) | cotan-raw | uniform | mean-value
IDX: text file of vertex indices (0-based, whitespace separated, # comments)
POS: text file with one "x y z" line per index of --moved, in the same order
)";

int Dispatch(std::vector<std::string> args);

}  // namespace

// One top-level handler: an exception that escaped a command (a bug, or a library's allocation
// failure) is a message and exit 1, never an abort.
int main(int argc, char** argv) {
  glass::ConfigureProcess();  // OpenBLAS single-threaded, large blocks kept: main's to decide
  try {
    return Dispatch(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::bad_alloc&) {
    std::cerr << "glass: out of memory\n";
  } catch (const std::exception& e) {
    std::cerr << "glass: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "glass: internal error (unknown exception)\n";
  }
  return 1;
}

namespace {

int Dispatch(std::vector<std::string> args) {
  if (args.empty() || args[0] == "help" || args[0] == "--help" || args[0] == "-h") {
    std::cout << kUsage;
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  if (cmd == "energy") return glass::cli::RunEnergy(args);
  if (cmd == "deform") return glass::cli::RunDeform(args);
  if (cmd == "demo") return glass::cli::RunDemo(args);
  if (cmd == "solvers") return glass::cli::RunSolvers(args);
  if (cmd == "project") return glass::cli::RunProject(args);
  if (cmd == "decimate") return glass::cli::RunDecimate(args);
  if (cmd == "transfer") return glass::cli::RunTransfer(args);
  if (cmd == "train") return glass::cli::RunTrain(args);
  if (cmd == "sample") return glass::cli::RunSample(args);
  if (cmd == "interpolate") return glass::cli::RunInterpolate(args);
  if (cmd == "encode") return glass::cli::RunEncode(args);
  if (cmd == "augment") return glass::cli::RunAugment(args);
  if (cmd == "eval") return glass::cli::RunEval(args);
  if (cmd == "baseline") return glass::cli::RunBaseline(args);
  if (cmd == "compare") return glass::cli::RunCompare(args);
  std::cerr << "glass: unknown command '" << cmd << "'\n" << kUsage;
  return 2;
}

}  // namespace
