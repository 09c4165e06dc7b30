#include "eval/mcmc.h"

#include <cmath>
#include <random>
#include <string>

namespace glass {

Status HmcOptions::Validate() const {
  const HmcOptions& o = *this;
  if (o.samples < 1) return InvalidArgument("hmc samples must be >= 1");
  if (o.chains < 1) return InvalidArgument("hmc chains must be >= 1");
  if (o.burn_in < 0) return InvalidArgument("hmc burn_in must be >= 0");
  if (o.thin < 1) return InvalidArgument("hmc thin must be >= 1");
  if (o.leapfrog_steps < 1) return InvalidArgument("hmc leapfrog_steps must be >= 1");
  if (!(o.step_size > 0)) return InvalidArgument("hmc step_size must be > 0");
  if (!(o.target_accept > 0 && o.target_accept < 1))
    return InvalidArgument("hmc target_accept must be in (0, 1)");
  if (!(o.prior_scale > 0)) return InvalidArgument("hmc prior_scale must be > 0");
  if (!(o.temperature > 0)) return InvalidArgument("hmc temperature must be > 0");
  return Status::Ok();
}

Result<HmcResult> LatentHmc(const ShapeVae& model, const std::vector<MatrixX3d>& landmarks,
                            const HmcOptions& o, const std::function<void(int, int)>& on_progress,
                            const std::atomic<bool>* stop) {
  GLASS_RETURN_IF_ERROR(o.Validate());
  if (landmarks.empty()) return InvalidArgument("hmc: no landmarks");
  Result<Eigen::MatrixXd> codes = model.Encode(landmarks);
  if (!codes.ok()) return codes.status();
  const int C = o.chains, K = model.latent_dim();
  const double inv_prior = 1.0 / (o.prior_scale * o.prior_scale), inv_t = 1.0 / o.temperature;
  Eigen::MatrixXd Z(C, K);
  for (int c = 0; c < C; ++c) Z.row(c) = codes->row(c % codes->rows());

  // U and ∇U for every chain (rows).
  auto potential = [&](const Eigen::MatrixXd& z, Eigen::VectorXd* U, Eigen::MatrixXd* G,
                       Eigen::VectorXd* E) -> Status {
    Eigen::MatrixXd gE;
    Result<Eigen::VectorXd> e = model.LatentEnergy(z, landmarks, &gE);
    if (!e.ok()) return e.status();
    *E = *e;
    *U = 0.5 * inv_prior * z.rowwise().squaredNorm() + inv_t * *e;
    *G = inv_prior * z + inv_t * gE;
    return Status::Ok();
  };

  std::mt19937_64 rng(static_cast<uint64_t>(o.seed));
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Eigen::VectorXd U, E;
  Eigen::MatrixXd G;
  GLASS_RETURN_IF_ERROR(potential(Z, &U, &G, &E));

  const int per_chain = (o.samples + C - 1) / C;
  const int planned = o.burn_in + per_chain * o.thin;
  HmcResult out;
  out.codes.resize(o.samples, K);
  int kept = 0, accepted = 0, proposed = 0;
  double eps = o.step_size, energy_sum = 0;
  for (int it = 0; it < planned; ++it) {
    if (stop && stop->load()) {
      out.interrupted = true;
      return out;
    }
    Eigen::MatrixXd P(C, K);
    for (Eigen::Index i = 0; i < P.size(); ++i) P.data()[i] = normal(rng);
    const Eigen::VectorXd H0 = U + 0.5 * P.rowwise().squaredNorm();
    Eigen::MatrixXd Zn = Z, Gn = G;
    Eigen::VectorXd Un = U, En = E;
    P -= 0.5 * eps * Gn;
    for (int l = 0; l < o.leapfrog_steps; ++l) {
      Zn += eps * P;
      GLASS_RETURN_IF_ERROR(potential(Zn, &Un, &Gn, &En));
      P -= (l + 1 < o.leapfrog_steps ? 1.0 : 0.5) * eps * Gn;
    }
    const Eigen::VectorXd H1 = Un + 0.5 * P.rowwise().squaredNorm();
    int acc = 0;
    for (int c = 0; c < C; ++c) {
      const double d = H0(c) - H1(c);
      if (std::isfinite(d) && (d >= 0 || uniform(rng) < std::exp(d))) {
        Z.row(c) = Zn.row(c);
        G.row(c) = Gn.row(c);
        U(c) = Un(c);
        E(c) = En(c);
        ++acc;
      }
    }
    if (it < o.burn_in) {
      // Robbins–Monro on log ε toward the target acceptance rate.
      eps *= std::exp(0.5 * (static_cast<double>(acc) / C - o.target_accept));
    } else {
      accepted += acc;
      proposed += C;
      if ((it - o.burn_in + 1) % o.thin == 0)
        for (int c = 0; c < C && kept < o.samples; ++c) {
          out.codes.row(kept++) = Z.row(c);
          energy_sum += E(c);
        }
    }
    if (on_progress) on_progress(it + 1, planned);
  }
  out.acceptance = proposed ? static_cast<double>(accepted) / proposed : 0.0;
  out.step_size = eps;
  out.mean_energy = energy_sum / kept;
  return out;
}

}  // namespace glass
