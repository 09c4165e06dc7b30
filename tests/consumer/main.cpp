// Uses glass::core and glass::vae through the installed headers and glassConfig.cmake: the exact
// ARAP energy of a generated tube (0 at rest, > 0 bent) and a decode of an untrained VAE.
#include <cstdio>

#include "io/normalization.h"
#include "shapes/primitives.h"
#include "solvers/arap_energy.h"
#include "vae/shape_vae.h"

int main() {
  const glass::Mesh tube = glass::TubeMesh(12, 8, 1.0, 4.0);
  const glass::ArapEnergy energy(tube.V, tube.F);
  glass::MatrixX3d bent = tube.V;
  bent.col(0) += 0.05 * bent.col(2).array().square().matrix();
  const double rest = energy.Value(tube.V), deformed = energy.Value(bent);
  glass::Result<glass::Normalization> norm = glass::FitBoundingBox(tube.V);
  if (!norm.ok()) return 1;
  glass::VaeOptions options;
  options.latent_dim = 4;
  options.encoder_hidden = {16};
  options.decoder_hidden = {16};
  glass::Result<glass::ShapeVae> vae = glass::ShapeVae::Create(
      options, tube.F, static_cast<int>(tube.V.rows()), *norm, /*seed=*/1, "cpu");
  if (!vae.ok()) {
    std::fprintf(stderr, "%s\n", vae.status().message().c_str());
    return 1;
  }
  const std::vector<glass::MatrixX3d> decoded = vae->Decode(vae->SampleCodes(2, 3));
  const bool ok = rest < 1e-20 && deformed > 0 && decoded.size() == 2 &&
                  decoded[0].rows() == tube.V.rows();
  std::printf("consumer: rest energy %g, bent %g, %zu decodes of %ld vertices: %s\n", rest,
              deformed, decoded.size(), static_cast<long>(decoded[0].rows()), ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
