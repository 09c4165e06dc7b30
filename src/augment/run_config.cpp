#include "augment/run_config.h"

#include <algorithm>
#include <string>

#include "common/limits.h"

namespace glass {

std::vector<int> RoundSeedOrder(SeedOrder order, int begin, int end) {
  const int n = std::max(0, end - begin);
  std::vector<int> seeds;
  seeds.reserve(n);
  if (order == SeedOrder::kId) {
    for (int k = 0; k < n; ++k) seeds.push_back(begin + k);
    return seeds;
  }
  int bits = 0;
  while ((int64_t{1} << bits) < n) ++bits;
  // k's bits reversed: the first 2^j of them are the multiples of 2^(bits − j).
  for (int64_t k = 0; k < (int64_t{1} << bits); ++k) {
    int64_t reversed = 0;
    for (int b = 0; b < bits; ++b)
      if ((k >> b) & 1) reversed |= int64_t{1} << (bits - 1 - b);
    if (reversed < n) seeds.push_back(begin + static_cast<int>(reversed));
  }
  return seeds;
}

Status AugmentOptions::Validate() const {
  auto bad = [](const std::string& what) { return InvalidArgument("augment." + what); };
  if (target < 1 || target > 10000000)
    return bad("target = " + std::to_string(target) + ": must be in [1, 10^7]");
  if (vertices < kMinVertices)
    return bad("vertices = " + std::to_string(vertices) +
               ": too few vertices to decimate to (at least " + std::to_string(kMinVertices) + ")");
  if (eigen_directions < 1) return bad("eigen_directions must be ≥ 1");
  if (samples < 1 || samples > kMaxSamples)
    return bad("samples must be in [1, " + std::to_string(kMaxSamples) + "]");
  if (!(delta > 0)) return bad("delta must be > 0");
  if (!(alpha_max > 0)) return bad("alpha_max must be > 0");
  if (!(jacobian_step >= 0 && jacobian_step <= 100))
    return bad("jacobian_step must be in [0, 100] (latent units; 0 = the exact Jacobian)");
  if (!(max_step_energy >= 0)) return bad("max_step_energy must be ≥ 0");
  if (max_halvings < 0) return bad("max_halvings must be ≥ 0");
  if (!(step_energy > 0)) return bad("step_energy must be > 0");
  if (step_evaluations < 1) return bad("step_evaluations must be ≥ 1");
  if (!(mmr_gamma >= 0 && mmr_gamma <= 1)) return bad("mmr_gamma must be in [0, 1]");
  if (!(tolerance > 0) || !(reject >= tolerance))
    return bad("tolerance must be > 0 and reject ≥ tolerance");
  if (max_rounds < 1) return bad("max_rounds must be ≥ 1");
  if (chain_steps < 1 || chain_steps > kMaxChainSteps)
    return bad("chain_steps = " + std::to_string(chain_steps) + ": must be in [1, " +
               std::to_string(kMaxChainSteps) + "]");
  if (first_epochs < 1) return bad("first_epochs must be ≥ 1");
  if (final_epochs < 0) return bad("final_epochs must be ≥ 0");
  if (final_patience < 0) return bad("final_patience must be ≥ 0");
  if (!(final_plateau_decay > 0 && final_plateau_decay <= 1))
    return bad("final_plateau_decay must be in (0, 1]");
  if (final_landmark_boost < 1 || final_landmark_boost > 16)
    return bad("final_landmark_boost must be in [1, 16]");
  if (keep_checkpoints < 0) return bad("keep_checkpoints must be ≥ 0");
  if (max_round_steps < 0) return bad("max_round_steps must be ≥ 0");
  GLASS_RETURN_IF_ERROR(CheckThreadCount("augment.threads", threads));
  return Status::Ok();
}

Status ReadRunConfig(ConfigNode& root, RunConfig* c) {
  Result<ConfigNode> vae = root.Section("vae");
  if (!vae.ok()) return vae.status();
  GLASS_RETURN_IF_ERROR(ReadConfig(*vae, &c->vae));
  Result<ConfigNode> train = root.Section("train");
  if (!train.ok()) return train.status();
  GLASS_RETURN_IF_ERROR(ReadConfig(*train, &c->train));
  Result<ConfigNode> augment = root.Section("augment");
  if (!augment.ok()) return augment.status();
  GLASS_RETURN_IF_ERROR(ReadConfig(*augment, &c->augment));
  // Value ranges now, naming the file, before any folder or tensor exists (the VAE's size is
  // checked again once the vertex count is known).
  for (const Status& s : {c->vae.Validate(), c->train.Validate(), c->augment.Validate()})
    if (!s.ok()) return Status(s.code(), root.where() + ": " + s.message());
  return Status::Ok();
}

Status ReadWrittenRunConfig(ConfigNode& root, RunConfig* c) {
  // Absent keys: written before the key existed, so the run resumes as it began.
  c->augment.orientations = OrientationMode::kKeep;
  c->augment.selection = CandidateSelection::kMmr;
  return ReadRunConfig(root, c);
}

void WriteRunConfig(const RunConfig& c, ConfigNode* root) {
  ConfigNode vae, train, augment;
  WriteConfig(c.vae, &vae);
  WriteConfig(c.train, &train);
  WriteConfig(c.augment, &augment);
  root->SetSection("vae", vae);
  root->SetSection("train", train);
  root->SetSection("augment", augment);
}

Result<RunConfig> ReadRunConfigFile(const std::string& path) {
  Result<ConfigNode> root = ConfigNode::ReadFile(path);
  if (!root.ok()) return root.status();
  RunConfig c;
  GLASS_RETURN_IF_ERROR(ReadRunConfig(*root, &c));
  GLASS_RETURN_IF_ERROR(root->CheckAllRead());
  return c;
}

}  // namespace glass
