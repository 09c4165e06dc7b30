#include "vae/arap_hessian_torch.h"

#include <algorithm>
#include <vector>

namespace glass {

namespace {

int Slot(const MeshTopology& t, int i, int j) {
  const auto b = t.ring.begin() + t.ring_offsets[i], e = t.ring.begin() + t.ring_offsets[i + 1];
  const auto it = std::lower_bound(b, e, j);
  return (it != e && *it == j) ? static_cast<int>(it - t.ring.begin()) : -1;
}

torch::Tensor Long(const std::vector<int64_t>& v) {
  return torch::tensor(v, torch::dtype(torch::kInt64));
}

}  // namespace

TorchArapHessian::TorchArapHessian(const MatrixX3i& F, int num_vertices, WeightType weights)
    : num_vertices_(num_vertices), weights_(weights) {
  const MeshTopology t = BuildTopology(num_vertices, F);
  std::vector<int64_t> si, sj;
  for (int i = 0; i < num_vertices; ++i)
    for (int k = t.ring_offsets[i]; k < t.ring_offsets[i + 1]; ++k) {
      si.push_back(i);
      sj.push_back(t.ring[k]);
    }
  slot_i_ = Long(si);
  slot_j_ = Long(sj);
  std::vector<int64_t> ca, cb, cd, s1, s2;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3), d = F(f, (c + 2) % 3);
      if (a == b || b == d || a == d) continue;
      ca.push_back(a);
      cb.push_back(b);
      cd.push_back(d);
      if (weights == WeightType::kMeanValue) {
        s1.push_back(Slot(t, a, b));
        s2.push_back(Slot(t, a, d));
      } else {
        s1.push_back(Slot(t, b, d));
        s2.push_back(Slot(t, d, b));
      }
    }
  corner_a_ = Long(ca);
  corner_b_ = Long(cb);
  corner_d_ = Long(cd);
  corner_slot1_ = Long(s1);
  corner_slot2_ = Long(s2);
}

torch::Tensor TorchArapHessian::SlotWeights(const torch::Tensor& X) const {
  const auto dev = X.device();
  const int64_t S = slot_i_.size(0);
  if (weights_ == WeightType::kUniform) return torch::ones({S}, X.options());
  const torch::Tensor pa = X.index_select(0, corner_a_.to(dev));
  const torch::Tensor eb = X.index_select(0, corner_b_.to(dev)) - pa;
  const torch::Tensor ed = X.index_select(0, corner_d_.to(dev)) - pa;
  const torch::Tensor cross = torch::linalg_cross(eb, ed, 1).norm(2, 1);
  const torch::Tensor dot = (eb * ed).sum(1);
  torch::Tensor w = torch::zeros({S}, X.options());
  if (weights_ == WeightType::kMeanValue) {
    const torch::Tensor lb = eb.norm(2, 1), ld = ed.norm(2, 1);
    const torch::Tensor tan_half = cross / (lb * ld + dot);
    w = w.index_add(0, corner_slot1_.to(dev), tan_half / lb);
    w = w.index_add(0, corner_slot2_.to(dev), tan_half / ld);
    return w;
  }
  const torch::Tensor half_cot = 0.5 * dot / cross;
  w = w.index_add(0, corner_slot1_.to(dev), half_cot);
  w = w.index_add(0, corner_slot2_.to(dev), half_cot);
  return weights_ == WeightType::kCotangentClamped ? w.clamp_min(0.0) : w;
}

torch::Tensor TorchArapHessian::Apply(const torch::Tensor& X, const torch::Tensor& U) const {
  const auto dev = X.device();
  const torch::Tensor si = slot_i_.to(dev), sj = slot_j_.to(dev);
  const torch::Tensor w = SlotWeights(X);                                 // (S)
  const torch::Tensor e = X.index_select(0, si) - X.index_select(0, sj);  // (S, 3)
  const torch::Tensor d = U.index_select(0, si) - U.index_select(0, sj);  // (S, 3, K)
  const torch::Tensor wd = w.view({-1, 1, 1}) * d;
  // L U: slot i → j adds w (U_i − U_j) to row i and its negative to row j.
  torch::Tensor LU = torch::zeros_like(U).index_add(0, si, wd).index_add(0, sj, -wd);
  // Bᵀ U (rotation space): row i gets Σ w [e]×ᵀ (U_i − U_j) = −Σ w e × (U_i − U_j).
  const torch::Tensor ex = e.unsqueeze(2).expand_as(d);
  const torch::Tensor BtU = torch::zeros_like(U).index_add(0, si, -torch::linalg_cross(ex, wd, 1));
  // C_i = Σ w (‖e‖² I − e eᵀ).
  const torch::Tensor eye = torch::eye(3, X.options());
  const torch::Tensor Ck = w.view({-1, 1, 1}) * ((e * e).sum(1).view({-1, 1, 1}) * eye -
                                                 e.unsqueeze(2) * e.unsqueeze(1));
  const torch::Tensor C = torch::zeros({num_vertices_, 3, 3}, X.options()).index_add(0, si, Ck);
  const torch::Tensor Z = torch::linalg_solve(C, BtU);  // (N, 3, K)
  // B Z: slot i → j adds w e × Z_i to row i and subtracts it from row j.
  const torch::Tensor bz = torch::linalg_cross(ex, w.view({-1, 1, 1}) * Z.index_select(0, si), 1);
  const torch::Tensor BZ = torch::zeros_like(U).index_add(0, si, bz).index_add(0, sj, -bz);
  return 2.0 * (LU - BZ);
}

torch::Tensor TorchArapHessian::LatentHessian(const torch::Tensor& X,
                                              const torch::Tensor& J) const {
  const int64_t K = J.size(2);
  const torch::Tensor HJ = Apply(X, J);
  const torch::Tensor Hbar = J.reshape({-1, K}).t().matmul(HJ.reshape({-1, K}));
  return 0.5 * (Hbar + Hbar.t());
}

}  // namespace glass
