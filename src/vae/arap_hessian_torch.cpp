#include "vae/arap_hessian_torch.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <vector>

#include "solvers/rotation.h"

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

TorchArapHessian::TorchArapHessian(const MatrixX3i& F, int num_vertices, WeightType weights,
                                   double damping)
    : num_vertices_(num_vertices), weights_(weights), damping_(damping) {
  const MeshTopology t = BuildTopology(num_vertices, F);
  std::vector<int64_t> si, sj;
  for (int i = 0; i < num_vertices; ++i)
    for (int k = t.ring_offsets[i]; k < t.ring_offsets[i + 1]; ++k) {
      si.push_back(i);
      sj.push_back(t.ring[k]);
    }
  slot_i_ = Long(si);
  slot_j_ = Long(sj);
  std::vector<int64_t> rev(si.size());
  for (size_t k = 0; k < si.size(); ++k)
    rev[k] = Slot(t, static_cast<int>(sj[k]), static_cast<int>(si[k]));
  slot_reverse_ = Long(rev);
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

namespace {

// idx (M) int64 indices into one pose of n vertices → (B·M) indices into B stacked poses.
torch::Tensor Stacked(const torch::Tensor& idx, int64_t B, int64_t n, const torch::Device& dev) {
  const torch::Tensor i = idx.to(dev);
  if (B == 1) return i;
  const torch::Tensor offsets = torch::arange(B, i.options()).mul_(n).unsqueeze(1);
  return (i.unsqueeze(0) + offsets).reshape({-1});
}

}  // namespace

torch::Tensor TorchArapHessian::SlotWeights(const torch::Tensor& X) const {
  const bool batched = X.dim() == 3;
  const int64_t B = batched ? X.size(0) : 1, n = num_vertices_;
  const auto dev = X.device();
  const int64_t S = slot_i_.size(0);
  if (weights_ == WeightType::kUniform)
    return batched ? torch::ones({B, S}, X.options()) : torch::ones({S}, X.options());
  const torch::Tensor P = X.reshape({B * n, 3});
  const torch::Tensor pa = P.index_select(0, Stacked(corner_a_, B, n, dev));
  const torch::Tensor eb = P.index_select(0, Stacked(corner_b_, B, n, dev)) - pa;
  const torch::Tensor ed = P.index_select(0, Stacked(corner_d_, B, n, dev)) - pa;
  const torch::Tensor cross = torch::linalg_cross(eb, ed, 1).norm(2, 1);
  const torch::Tensor dot = (eb * ed).sum(1);
  const torch::Tensor s1 = Stacked(corner_slot1_, B, S, dev),
                      s2 = Stacked(corner_slot2_, B, S, dev);
  torch::Tensor w = torch::zeros({B * S}, X.options());
  if (weights_ == WeightType::kMeanValue) {
    const torch::Tensor lb = eb.norm(2, 1), ld = ed.norm(2, 1);
    const torch::Tensor tan_half = cross / (lb * ld + dot);
    w = w.index_add(0, s1, tan_half / lb).index_add(0, s2, tan_half / ld);
  } else {
    const torch::Tensor half_cot = 0.5 * dot / cross;
    w = w.index_add(0, s1, half_cot).index_add(0, s2, half_cot);
    if (weights_ == WeightType::kCotangentClamped) w = w.clamp_min(0.0);
  }
  return batched ? w.reshape({B, S}) : w;
}

namespace {

// a × b per row for a (M, 3) and fields b (M, 3, K): (M, 3, K).
torch::Tensor Cross(const torch::Tensor& a, const torch::Tensor& b) {
  const torch::Tensor a0 = a.select(1, 0).unsqueeze(1), a1 = a.select(1, 1).unsqueeze(1),
                      a2 = a.select(1, 2).unsqueeze(1);
  const torch::Tensor b0 = b.select(1, 0), b1 = b.select(1, 1), b2 = b.select(1, 2);
  return torch::stack({a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0}, 1);
}

}  // namespace

torch::Tensor TorchArapHessian::Apply(const torch::Tensor& X, const torch::Tensor& U) const {
  const bool batched = X.dim() == 3;
  const int64_t B = batched ? X.size(0) : 1, n = num_vertices_, K = U.size(-1);
  const auto dev = X.device();
  const int64_t S = slot_i_.size(0);
  const torch::Tensor si = Stacked(slot_i_, B, n, dev), sj = Stacked(slot_j_, B, n, dev);
  const torch::Tensor rev = Stacked(slot_reverse_, B, S, dev);
  const torch::Tensor P = X.reshape({B * n, 3});
  const torch::Tensor V = U.reshape({B * n, 3, K});
  const torch::Tensor w = SlotWeights(X).reshape({B * S});
  const torch::Tensor e = P.index_select(0, si) - P.index_select(0, sj);  // (B·S, 3)
  // Slot i → j adds w(U_i − U_j) to row i of L U and its negative to row j, so row i is
  // Σ_j s_ij (U_i − U_j) with s_ij = w_ij + w_ji; Bᵀ U row i is −Σ_j w_ij e_ij × (U_i − U_j)
  // = −g_i × U_i + Σ_j q_ij × U_j with q_ij = w_ij e_ij, g_i = Σ_j q_ij. Written this way both
  // share one gather of U_j and one scatter, the only work on (slots × 3 × K) tensors.
  const torch::Tensor sw = w + w.index_select(0, rev);
  const torch::Tensor q = w.unsqueeze(1) * e;
  const torch::Tensor g = torch::zeros({B * n, 3}, X.options()).index_add(0, si, q);
  const torch::Tensor deg = torch::zeros({B * n}, X.options()).index_add(0, si, sw);
  const torch::Tensor Uj = V.index_select(0, sj);  // (B·S, 3, K)
  const torch::Tensor acc =
      torch::zeros({B * n, 6, K}, X.options())
          .index_add(0, si, torch::cat({sw.view({-1, 1, 1}) * Uj, Cross(q, Uj)}, 1));
  const torch::Tensor LU = deg.view({-1, 1, 1}) * V - acc.narrow(1, 0, 3);
  const torch::Tensor BtU = acc.narrow(1, 3, 3) - Cross(g, V);
  // C_i = Σ w (‖e‖² I − e eᵀ), symmetric: its six entries as (B·N) vectors.
  const torch::Tensor ee = e.unsqueeze(2) * e.unsqueeze(1);  // (B·S, 3, 3)
  const torch::Tensor sq = ee.diagonal(0, 1, 2).sum(1);      // (B·S)
  torch::Tensor Cs =
      torch::zeros({B * n, 6}, X.options())
          .index_add(0, si,
                     w.unsqueeze(1) *
                         torch::stack(
                             {sq - ee.select(1, 0).select(1, 0), sq - ee.select(1, 1).select(1, 1),
                              sq - ee.select(1, 2).select(1, 2), -ee.select(1, 0).select(1, 1),
                              -ee.select(1, 0).select(1, 2), -ee.select(1, 1).select(1, 2)},
                             1));
  if (damping_ > 0) {
    const torch::Tensor tr = Cs.narrow(1, 0, 3).sum(1, true);
    Cs = Cs + torch::cat({damping_ * (tr / 3.0 + 1e-30) * torch::ones({1, 3}, X.options()),
                          torch::zeros({B * n, 3}, X.options())},
                         1);
  }
  // Z = C⁻¹ Bᵀ U by the adjugate: far cheaper than a batched LAPACK solve of 3×3 systems.
  const torch::Tensor a = Cs.select(1, 0), b = Cs.select(1, 1), c = Cs.select(1, 2),
                      d = Cs.select(1, 3), f = Cs.select(1, 4), h = Cs.select(1, 5);
  const torch::Tensor A00 = b * c - h * h, A01 = f * h - d * c, A02 = d * h - f * b;
  const torch::Tensor A11 = a * c - f * f, A12 = d * f - a * h, A22 = a * b - d * d;
  const torch::Tensor inv_det = 1.0 / (a * A00 + d * A01 + f * A02);
  const torch::Tensor Cinv =
      (torch::stack({A00, A01, A02, A01, A11, A12, A02, A12, A22}, 1) * inv_det.unsqueeze(1))
          .view({B * n, 3, 3});
  const torch::Tensor Z = torch::matmul(Cinv, BtU);  // (B·N, 3, K)
  // B Z: slot i → j adds q_ij × Z_i to row i and subtracts it from row j, so row j is
  // g_j × Z_j − Σ_i q_ij × Z_i, the sum taken over j's own slots j → i through q's reverse.
  const torch::Tensor BZ =
      Cross(g, Z) -
      torch::zeros_like(V).index_add(0, si, Cross(q.index_select(0, rev), Z.index_select(0, sj)));
  return (2.0 * (LU - BZ)).reshape(U.sizes());
}

torch::Tensor TorchArapHessian::RestNorm(const torch::Tensor& X) const {
  const bool batched = X.dim() == 3;
  const int64_t B = batched ? X.size(0) : 1, n = num_vertices_;
  const auto dev = X.device();
  const torch::Tensor P = X.reshape({B * n, 3});
  const torch::Tensor e = P.index_select(0, Stacked(slot_i_, B, n, dev)) -
                          P.index_select(0, Stacked(slot_j_, B, n, dev));
  const torch::Tensor r =
      (SlotWeights(X).reshape({B, -1}) * (e * e).sum(1).reshape({B, -1})).sum(1);
  return batched ? r : r.squeeze(0);
}

torch::Tensor TorchArapHessian::Energy(const torch::Tensor& X, const torch::Tensor& Y) const {
  const bool batched = X.dim() == 3;
  const int64_t B = batched ? X.size(0) : 1, n = num_vertices_;
  const auto dev = X.device();
  const torch::Tensor si = Stacked(slot_i_, B, n, dev), sj = Stacked(slot_j_, B, n, dev);
  const torch::Tensor P = X.reshape({B * n, 3}), Q = Y.reshape({B * n, 3});
  const torch::Tensor e = P.index_select(0, si) - P.index_select(0, sj);  // rest edges (B·S, 3)
  const torch::Tensor d = Q.index_select(0, si) - Q.index_select(0, sj);  // deformed edges
  const torch::Tensor w = SlotWeights(X).reshape({-1});
  torch::Tensor R;
  {
    torch::NoGradGuard no_grad;
    // S_i = Σ_j w_ij d_ij e_ijᵀ; R_i maximises tr(R_iᵀ S_i) (solvers/rotation.h: the signed
    // Jacobi SVD, ~0.1 µs per vertex, far below a batched LAPACK SVD).
    const torch::Tensor S =
        torch::zeros({B * n, 3, 3}, X.options())
            .index_add(0, si, w.view({-1, 1, 1}) * d.unsqueeze(2) * e.unsqueeze(1))
            .to(torch::kCPU, torch::kDouble)
            .contiguous();
    torch::Tensor Rc = torch::empty_like(S);
    const double* sp = S.data_ptr<double>();
    double* rp = Rc.data_ptr<double>();
    at::parallel_for(0, B * n, 256, [&](int64_t begin, int64_t end) {
      for (int64_t v = begin; v < end; ++v) {
        using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
        Eigen::Map<RowMajor3>(rp + 9 * v) =
            OptimalRotation(Eigen::Map<const RowMajor3>(sp + 9 * v));
      }
    });
    R = Rc.to(X.device(), X.scalar_type());  // (B·N, 3, 3)
  }
  // R_i e_ij elementwise: a batched matmul of 3×3 matrices costs ~1 µs each on the CPU.
  const torch::Tensor Re = (R.index_select(0, si) * e.unsqueeze(1)).sum(2);
  const torch::Tensor r = (w * (d - Re).square().sum(1)).reshape({B, -1}).sum(1);
  return batched ? r : r.squeeze(0);
}

torch::Tensor TorchArapHessian::LatentHessian(const torch::Tensor& X,
                                              const torch::Tensor& J) const {
  const bool batched = X.dim() == 3;
  const int64_t B = batched ? X.size(0) : 1, K = J.size(-1);
  const torch::Tensor HJ = Apply(X, J).reshape({B, -1, K});
  const torch::Tensor Hbar = torch::matmul(J.reshape({B, -1, K}).transpose(1, 2), HJ);
  const torch::Tensor sym = 0.5 * (Hbar + Hbar.transpose(1, 2));
  return batched ? sym : sym.squeeze(0);
}

}  // namespace glass
