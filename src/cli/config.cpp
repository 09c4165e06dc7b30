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

void AddConfigFlags(CommandSpec* spec) {
  spec->Option("config", "FILE", "JSON config (sections vae, train, augment); flags override it");
  spec->Option("device", "cpu|cuda", "torch device", "cpu");
}

void AddTrainFlags(const GlassConfig& c, CommandSpec* spec) {
  spec->Option("epochs", "N", "training epochs at most (train.epochs)",
               std::to_string(c.train.epochs));
  spec->Option("latent", "K", "latent code size (vae.latent_dim)",
               std::to_string(c.vae.latent_dim));
  spec->Option("sigma", "S", "ARAPReg weight on the relative energy (train.sigma; 0 = vanilla VAE)",
               FormatNumber(c.train.sigma));
  spec->Option("architecture", "flat|point-mlp", "encoder (vae.architecture)",
               EnumName(c.vae.architecture, ArchitectureNames()));
  spec->Option("batch", "B", "shapes per Adam step (train.batch_size)",
               std::to_string(c.train.batch_size));
  spec->Option("lr", "LR", "Adam step size (train.learning_rate)",
               FormatNumber(c.train.learning_rate));
  spec->Option("patience", "P", "early-stopping patience in epochs, 0 = off (train.patience)",
               std::to_string(c.train.patience));
  spec->Option("energy-samples", "M", "shapes per batch in ARAPReg, 0 = all (train.energy_samples)",
               std::to_string(c.train.energy_samples));
  spec->Option("energy-probes", "P",
               "probe directions per shape in ARAPReg, 0 = exact (train.energy_probes)",
               std::to_string(c.train.energy_probes));
  spec->Option("micro-batches", "S",
               "fixed shards of each batch, their gradients summed exactly: the weights depend on "
               "S, never on the MPI rank count (train.micro_batches; 0 = one per rank)",
               std::to_string(c.train.micro_batches));
}

void AddRunFlags(CommandSpec* spec) {
  AddConfigFlags(spec);
  spec->Option("mpi-timeout", "S",
               "under mpirun: the longest a rank waits in a collective before the job is ended "
               "with a message (a rank died or hangs; rank 0's own reading and writing between "
               "phases counts)",
               "600");
  const GlassConfig defaults;
  AddTrainFlags(defaults, spec);
  spec->Fields(defaults.augment);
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
  GLASS_RETURN_IF_ERROR(int_flag("micro-batches", &c->train.micro_batches));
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
