#include "cli/config.h"

namespace glass::cli {

Result<GlassConfig> LoadGlassConfig(const Args& args, const GlassConfig& base) {
  GlassConfig c = base;
  if (!args.Has("config")) return c;
  const std::string file = args.Get("config");
  Result<ConfigNode> root = ConfigNode::ReadFile(file);
  if (!root.ok()) return root.status();
  GLASS_RETURN_IF_ERROR(ReadRunConfig(*root, &c));
  GLASS_RETURN_IF_ERROR(root->CheckAllRead());
  return c;
}

std::string DumpGlassConfig(const GlassConfig& c) {
  ConfigNode root;
  WriteRunConfig(c, &root);
  return root.Dump();
}

Status ApplyTrainFlags(const Args& a, GlassConfig* c) {
  auto int_flag = [&](const char* name, auto* target) -> Status {
    if (!a.Has(name)) return Status::Ok();
    Result<int> v = a.GetInt(name, 0);
    if (!v.ok()) return v.status();
    *target = *v;
    return Status::Ok();
  };
  auto double_flag = [&](const char* name, double* target) -> Status {
    if (!a.Has(name)) return Status::Ok();
    Result<double> v = a.GetDouble(name, 0);
    if (!v.ok()) return v.status();
    *target = *v;
    return Status::Ok();
  };
  GLASS_RETURN_IF_ERROR(int_flag("epochs", &c->train.epochs));
  GLASS_RETURN_IF_ERROR(int_flag("latent", &c->vae.latent_dim));
  GLASS_RETURN_IF_ERROR(int_flag("batch", &c->train.batch_size));
  GLASS_RETURN_IF_ERROR(int_flag("seed", &c->train.seed));
  GLASS_RETURN_IF_ERROR(int_flag("threads", &c->train.threads));
  GLASS_RETURN_IF_ERROR(int_flag("patience", &c->train.patience));
  GLASS_RETURN_IF_ERROR(int_flag("energy-samples", &c->train.energy_samples));
  GLASS_RETURN_IF_ERROR(int_flag("energy-probes", &c->train.energy_probes));
  GLASS_RETURN_IF_ERROR(double_flag("sigma", &c->train.sigma));
  GLASS_RETURN_IF_ERROR(double_flag("lr", &c->train.learning_rate));
  GLASS_RETURN_IF_ERROR(double_flag("limp", &c->train.limp_weight));
  if (a.Has("device")) c->train.device = a.Get("device");
  if (a.Has("architecture")) {
    const std::string arch = a.Get("architecture");
    std::string valid;
    if (!FindEnum(arch, ArchitectureNames(), &c->vae.architecture, &valid))
      return UsageError("--architecture '" + arch + "': use flat or point-mlp");
  }
  // The config file's values were checked when it was read: what fails now came from a flag.
  if (Status s = c->train.Validate(); !s.ok()) return UsageError(s.message());
  return Status::Ok();
}

}  // namespace glass::cli
