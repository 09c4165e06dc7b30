// The Deep-MCMC baseline of the paper's Table 1 (after Shahbaba et al. 2019): Hamiltonian Monte
// Carlo in a trained VAE's latent space on the deformation energy, the kept codes decoded as the
// generated set.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "common/mesh.h"
#include "common/status.h"
#include "io/config.h"
#include "vae/shape_vae.h"

namespace glass {

struct HmcOptions {
  int samples = 2000;  // codes kept in total, over all chains
  int chains = 20;     // run side by side (one batched decode per leapfrog step)
  int burn_in = 20;    // transitions per chain discarded; the step size adapts during them
  int thin = 1;        // keep every thin-th transition after burn-in
  // L per transition. Each leapfrog step is one batched decode and energy gradient of every
  // chain, the whole cost of the sampler (measured ad hoc, not benchmarked: ~0.3 s for 20 chains
  // of 1000 vertices against 3 landmarks on 2 cores): 3 keeps 2000 samples to minutes.
  int leapfrog_steps = 3;
  double step_size = 0.01;  // initial ε (latent units), then adapted toward target_accept
  double target_accept = 0.65;
  // The potential U(z) = ½‖z‖² / prior_scale² + E(z) / temperature, E(z) = the smallest
  // relative ARAP energy of D(z) against the landmarks (ShapeVae::LatentEnergy). prior_scale 0.1
  // matches the scale at which the VAE baselines are sampled for coverage (the authors' choice).
  double prior_scale = 0.1;
  double temperature = 1e-3;
  int64_t seed = 0;

  template <class V>
  void VisitFields(V& v) {
    v.Field("chains", chains, "chains side by side");
    v.Field("burn_in", burn_in, "discarded transitions per chain");
    v.Field("thin", thin, "keep every n-th transition");
    v.Field("leapfrog_steps", leapfrog_steps, "leapfrog steps per transition");
    v.Field("step_size", step_size, "initial leapfrog step");
    v.Field("target_accept", target_accept, "acceptance rate the step adapts to");
    v.Field("prior_scale", prior_scale, "scale of the Gaussian prior");
    v.Field("temperature", temperature, "T of the energy term");
    v.Field("seed", seed, "random seed");
  }
  Status Validate() const;  // error naming the bad field
};

struct HmcResult {
  Eigen::MatrixXd codes;     // samples × K, chain-major in the order kept
  double acceptance = 0.0;   // after burn-in, over all chains
  double step_size = 0.0;    // ε after adaptation
  double mean_energy = 0.0;  // mean E(z) of the kept codes
  bool interrupted = false;  // the stop flag ended sampling early (codes incomplete)
};

// Chains start at the landmarks' codes (chain c at landmark c mod #landmarks). on_progress (if
// set) gets (transitions done, transitions planned) per chain after each transition; `stop` (if
// set) is polled between transitions. Errors: bad options, no landmarks or a topology mismatch,
// a non-finite energy.
Result<HmcResult> LatentHmc(const ShapeVae& model, const std::vector<MatrixX3d>& landmarks,
                            const HmcOptions& options = {},
                            const std::function<void(int, int)>& on_progress = {},
                            const std::atomic<bool>* stop = nullptr);

}  // namespace glass
