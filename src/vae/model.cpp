#include "vae/model.h"

#include <cstdio>

#include "vae/parallel_linear.h"

namespace glass {

Status VaeOptions::Validate() const {
  if (num_vertices != 0 && num_vertices < 3)
    return InvalidArgument("the VAE needs at least 3 vertices, got " +
                           std::to_string(num_vertices));
  if (latent_dim < 1 || latent_dim > kMaxLatent)
    return InvalidArgument("vae.latent_dim = " + std::to_string(latent_dim) + ": must be in [1, " +
                           std::to_string(kMaxLatent) + "]");
  const std::pair<const char*, const std::vector<int64_t>*> lists[] = {
      {"encoder_hidden", &encoder_hidden},
      {"point_hidden", &point_hidden},
      {"decoder_hidden", &decoder_hidden}};
  for (const auto& [name, widths] : lists)
    for (int64_t h : *widths)
      if (h < 1 || h > kMaxWidth)
        return InvalidArgument(std::string("vae.") + name + ": width " + std::to_string(h) +
                               " is not in [1, " + std::to_string(kMaxWidth) + "]");
  if (architecture == VaeArchitecture::kFlat && encoder_hidden.empty())
    return InvalidArgument("vae.encoder_hidden must not be empty for the flat architecture");
  if (decoder_hidden.empty()) return InvalidArgument("vae.decoder_hidden must not be empty");
  if (num_vertices > 0 && ParameterCount() > kMaxParameters) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the VAE would have %.3g weights at %lld vertices (limit %.3g: 16 bytes each "
                  "to train); use narrower vae.encoder_hidden / decoder_hidden",
                  ParameterCount(), static_cast<long long>(num_vertices), kMaxParameters);
    return InvalidArgument(buf);
  }
  return Status::Ok();
}

double VaeOptions::ParameterCount() const {
  // Linear layers in → out: (in + 1)·out weights and biases, counted in double (no overflow).
  auto chain = [](double in, const std::vector<int64_t>& widths, double out) {
    double n = 0;
    for (int64_t h : widths) {
      n += (in + 1) * static_cast<double>(h);
      in = static_cast<double>(h);
    }
    return n + (in + 1) * out;
  };
  const double n3 = 3.0 * static_cast<double>(num_vertices), K = static_cast<double>(latent_dim);
  const double decoder = chain(K, decoder_hidden, n3);
  if (architecture == VaeArchitecture::kFlat) return chain(n3, encoder_hidden, 2 * K) + decoder;
  // Per-point MLP 3 → … → K with batch norm, pooled K → K, then K → 2K heads.
  double batch_norm = 2 * K;  // a scale and a shift per channel
  for (int64_t h : point_hidden) batch_norm += 2.0 * static_cast<double>(h);
  return chain(3, point_hidden, K) + batch_norm + (K + 1) * K + (K + 1) * 2 * K + decoder;
}

VaeImpl::VaeImpl(const VaeOptions& o) : options_(o) {
  const int64_t n3 = 3 * o.num_vertices, K = o.latent_dim;
  int64_t features = 0;
  if (o.architecture == VaeArchitecture::kFlat) {
    encoder_ = torch::nn::Sequential();
    int64_t in = n3;
    for (int64_t h : o.encoder_hidden) {
      encoder_layers_.push_back(torch::nn::Linear(in, h));
      encoder_->push_back(encoder_layers_.back());
      encoder_->push_back(torch::nn::ReLU());
      in = h;
    }
    features = in;
    register_module("encoder", encoder_);
  } else {
    // Per-point shared MLP with batch normalisation, as in the authors' release.
    point_encoder_ = torch::nn::Sequential();
    int64_t in = 3;
    std::vector<int64_t> widths = o.point_hidden;
    widths.push_back(K);
    for (int64_t h : widths) {
      point_encoder_->push_back(torch::nn::Linear(in, h));
      point_encoder_->push_back(torch::nn::BatchNorm1d(h));
      point_encoder_->push_back(torch::nn::ReLU());
      in = h;
    }
    pool_fc_ = torch::nn::Linear(K, K);
    features = K;
    register_module("point_encoder", point_encoder_);
    register_module("pool_fc", pool_fc_);
  }
  mean_head_ = register_module("mean_head", torch::nn::Linear(features, K));
  log_std_head_ = register_module("log_std_head", torch::nn::Linear(features, K));
  int64_t in = K;
  std::vector<int64_t> widths = o.decoder_hidden;
  widths.push_back(n3);
  for (size_t l = 0; l < widths.size(); ++l) {
    decoder_.push_back(
        register_module("decoder" + std::to_string(l), torch::nn::Linear(in, widths[l])));
    in = widths[l];
  }
}

VaeEncoding VaeImpl::Encode(const torch::Tensor& x) {
  const int64_t B = x.size(0);
  torch::Tensor f;
  if (options_.architecture == VaeArchitecture::kFlat) {
    f = x.reshape({B, -1});
    for (const torch::nn::Linear& l : encoder_layers_)
      f = torch::relu(ParallelLinear(f, l->weight, l->bias));
  } else {
    // BatchNorm1d over all points of the batch: (B·N, C).
    const torch::Tensor p = point_encoder_->forward(x.reshape({-1, 3}));
    f = pool_fc_->forward(std::get<0>(p.reshape({B, options_.num_vertices, -1}).max(1)));
  }
  return {ParallelLinear(f, mean_head_->weight, mean_head_->bias),
          ParallelLinear(f, log_std_head_->weight, log_std_head_->bias)};
}

torch::Tensor VaeImpl::Decode(const torch::Tensor& z) {
  torch::Tensor h = options_.normalize_codes ? z / z.norm(2, 1, true) : z;
  for (size_t l = 0; l < decoder_.size(); ++l) {
    h = ParallelLinear(h, decoder_[l]->weight, decoder_[l]->bias);
    if (l + 1 < decoder_.size()) h = torch::relu(h);
  }
  return h.reshape({z.size(0), options_.num_vertices, 3});
}

torch::Tensor VaeImpl::DecoderJacobian(const torch::Tensor& z) {
  // J_l = W_l diag(mask_{l−1}) J_{l−1}, starting from J_0 = I (B, K, K).
  const int64_t B = z.size(0), K = z.size(1);
  torch::Tensor h = z;
  torch::Tensor J = torch::eye(K, z.options()).expand({B, K, K});
  if (options_.normalize_codes) {
    const torch::Tensor r = z.norm(2, 1, true);  // (B, 1)
    h = z / r;
    J = (J - h.unsqueeze(2) * h.unsqueeze(1)) / r.unsqueeze(2);
  }
  for (size_t l = 0; l < decoder_.size(); ++l) {
    const torch::Tensor a = decoder_[l]->forward(h);
    J = torch::matmul(decoder_[l]->weight, J);  // (B, out, K)
    if (l + 1 < decoder_.size()) {
      const torch::Tensor mask = (a > 0).to(z.scalar_type());
      J = J * mask.unsqueeze(2);
      h = torch::relu(a);
    }
  }
  return J.reshape({B, options_.num_vertices, 3, K});
}

torch::Tensor VaeImpl::DecoderJvp(const torch::Tensor& z, const torch::Tensor& V) {
  return DecodeWithJvp(z, V).second;
}

std::pair<torch::Tensor, torch::Tensor> VaeImpl::DecodeWithJvp(const torch::Tensor& z,
                                                               const torch::Tensor& V,
                                                               const torch::Tensor& rows) {
  const int64_t B = z.size(0), M = V.size(0), P = V.size(2);
  auto pick = [&](const torch::Tensor& t) { return rows.defined() ? t.index_select(0, rows) : t; };
  torch::Tensor h = z;
  torch::Tensor U = V.transpose(1, 2);  // (M, P, K)
  if (options_.normalize_codes) {
    const torch::Tensor r = z.norm(2, 1, true);
    h = z / r;
    const torch::Tensor hm = pick(h), rm = pick(r);
    U = (U - torch::matmul(U, hm.unsqueeze(2)) * hm.unsqueeze(1)) / rm.unsqueeze(2);
  }
  for (size_t l = 0; l < decoder_.size(); ++l) {
    const torch::Tensor& W = decoder_[l]->weight;
    const torch::Tensor both =
        ParallelLinear(torch::cat({h, U.reshape({M * P, -1})}, 0), W);  // (B + M·P, out)
    const torch::Tensor a = both.narrow(0, 0, B) + decoder_[l]->bias;
    U = both.narrow(0, B, M * P).reshape({M, P, -1});
    if (l + 1 < decoder_.size()) {
      U = U * pick(a > 0).to(z.scalar_type()).unsqueeze(1);
      h = torch::relu(a);
    } else {
      h = a;
    }
  }
  return {h.reshape({B, options_.num_vertices, 3}),
          U.transpose(1, 2).reshape({M, options_.num_vertices, 3, P})};
}

}  // namespace glass
