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
  ring_offsets_ = Long(std::vector<int64_t>(t.ring_offsets.begin(), t.ring_offsets.end()));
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
  return ApplyDamped(X, U, damping_);
}

torch::Tensor TorchArapHessian::ApplyDamped(const torch::Tensor& X, const torch::Tensor& U,
                                            double damping) const {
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
  // C_i = 0 (a vertex in no face, or every weight of its ring clamped to 0) goes with B_i = 0:
  // its rotation term is exactly 0, the limit of B C⁻¹ Bᵀ, where the adjugate would give 0·∞.
  const torch::Tensor tr = Cs.narrow(1, 0, 3).sum(1, true);  // (B·n, 1)
  const torch::Tensor has_ring = tr.squeeze(1) > 0;
  if (damping > 0) {
    Cs = Cs + torch::cat({damping * (tr / 3.0 + 1e-30) * torch::ones({1, 3}, X.options()),
                          torch::zeros({B * n, 3}, X.options())},
                         1);
  }
  // Z = C⁻¹ Bᵀ U by the adjugate: far cheaper than a batched LAPACK solve of 3×3 systems.
  const torch::Tensor a = Cs.select(1, 0), b = Cs.select(1, 1), c = Cs.select(1, 2),
                      d = Cs.select(1, 3), f = Cs.select(1, 4), h = Cs.select(1, 5);
  const torch::Tensor A00 = b * c - h * h, A01 = f * h - d * c, A02 = d * h - f * b;
  const torch::Tensor A11 = a * c - f * f, A12 = d * f - a * h, A22 = a * b - d * d;
  const torch::Tensor det = a * A00 + d * A01 + f * A02;
  // (The inner where keeps 1/det's gradient finite on the masked vertices.)
  const torch::Tensor inv_det = torch::where(
      has_ring, 1.0 / torch::where(has_ring, det, torch::ones_like(det)), torch::zeros_like(det));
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

namespace {

// Per-pose quantities of H(X) = 2 (L − B C⁻¹ Bᵀ) (see Apply), for B stacked poses of n vertices:
// per slot k (i → j) s_k = w_ij + w_ji and q_k = w_ij e_ij, q of the reverse slot, and per vertex
// g_i = Σ q, deg_i = Σ s and C_i⁻¹ (row-major 3×3).
struct PoseTerms {
  torch::Tensor s, q, q_rev;   // (B·S), (B·S, 3), (B·S, 3)
  torch::Tensor g, deg, cinv;  // (B·n, 3), (B·n), (B·n, 9)
};

// The mesh's index tables as raw pointers (TorchArapHessian's members) for the fused kernels.
struct Topology {
  const int64_t *offsets, *slot_j, *slot_rev;
  const int64_t *corner_a, *corner_b, *corner_d, *corner_s1, *corner_s2;
  int64_t corners, n, S;
  WeightType weights;
  double damping;
};

// PoseTerms of B poses X (B, n, 3): the slot weights exactly as SlotWeights computes them, then
// s, q, g, deg and C⁻¹ (C damped as in Apply), one pose per task.
template <class T>
void ComputePoseTerms(const Topology& tp, const T* X, int64_t B, PoseTerms* t) {
  T* s = t->s.data_ptr<T>();
  T* q = t->q.data_ptr<T>();
  T* qr = t->q_rev.data_ptr<T>();
  T* g = t->g.data_ptr<T>();
  T* deg = t->deg.data_ptr<T>();
  T* ci = t->cinv.data_ptr<T>();
  const int64_t n = tp.n, S = tp.S;
  at::parallel_for(0, B, 1, [&](int64_t begin, int64_t end) {
    std::vector<T> w(S);
    for (int64_t b = begin; b < end; ++b) {
      const T* P = X + b * n * 3;
      if (tp.weights == WeightType::kUniform) {
        std::fill(w.begin(), w.end(), T(1));
      } else {
        std::fill(w.begin(), w.end(), T(0));
        for (int64_t c = 0; c < tp.corners; ++c) {
          const T* pa = P + 3 * tp.corner_a[c];
          const T* pb = P + 3 * tp.corner_b[c];
          const T* pd = P + 3 * tp.corner_d[c];
          const T eb[3] = {pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]};
          const T ed[3] = {pd[0] - pa[0], pd[1] - pa[1], pd[2] - pa[2]};
          const T cx = eb[1] * ed[2] - eb[2] * ed[1], cy = eb[2] * ed[0] - eb[0] * ed[2],
                  cz = eb[0] * ed[1] - eb[1] * ed[0];
          const T cross = std::sqrt(cx * cx + cy * cy + cz * cz);
          const T dot = eb[0] * ed[0] + eb[1] * ed[1] + eb[2] * ed[2];
          if (tp.weights == WeightType::kMeanValue) {
            const T lb = std::sqrt(eb[0] * eb[0] + eb[1] * eb[1] + eb[2] * eb[2]);
            const T ld = std::sqrt(ed[0] * ed[0] + ed[1] * ed[1] + ed[2] * ed[2]);
            const T tan_half = cross / (lb * ld + dot);
            w[tp.corner_s1[c]] += tan_half / lb;
            w[tp.corner_s2[c]] += tan_half / ld;
          } else {
            const T half_cot = T(0.5) * dot / cross;
            w[tp.corner_s1[c]] += half_cot;
            w[tp.corner_s2[c]] += half_cot;
          }
        }
        if (tp.weights == WeightType::kCotangentClamped)
          for (T& x : w) x = std::max(x, T(0));
      }
      for (int64_t i = 0; i < n; ++i) {
        const T* pi = P + 3 * i;
        T gi[3] = {0, 0, 0}, di = 0, C[6] = {0, 0, 0, 0, 0, 0};  // xx yy zz xy xz yz
        for (int64_t k = tp.offsets[i]; k < tp.offsets[i + 1]; ++k) {
          const T* pj = P + 3 * tp.slot_j[k];
          const T e[3] = {pi[0] - pj[0], pi[1] - pj[1], pi[2] - pj[2]};
          const T wk = w[k], sk = wk + w[tp.slot_rev[k]];
          const int64_t ks = b * S + k;
          s[ks] = sk;
          di += sk;
          for (int c = 0; c < 3; ++c) {
            q[3 * ks + c] = wk * e[c];
            gi[c] += wk * e[c];
          }
          const T sq = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
          C[0] += wk * (sq - e[0] * e[0]);
          C[1] += wk * (sq - e[1] * e[1]);
          C[2] += wk * (sq - e[2] * e[2]);
          C[3] -= wk * e[0] * e[1];
          C[4] -= wk * e[0] * e[2];
          C[5] -= wk * e[1] * e[2];
        }
        const int64_t v = b * n + i;
        deg[v] = di;
        for (int c = 0; c < 3; ++c) g[3 * v + c] = gi[c];
        const T tr = C[0] + C[1] + C[2];
        const bool has_ring = tr > T(0);  // else C⁻¹ = 0, as in Apply
        if (tp.damping > 0) {
          const T add = static_cast<T>(tp.damping) * (tr / T(3) + T(1e-30));
          C[0] += add;
          C[1] += add;
          C[2] += add;
        }
        // C⁻¹ by the adjugate, as Apply.
        const T a = C[0], bb = C[1], c = C[2], d = C[3], f = C[4], h = C[5];
        const T A00 = bb * c - h * h, A01 = f * h - d * c, A02 = d * h - f * bb;
        const T A11 = a * c - f * f, A12 = d * f - a * h, A22 = a * bb - d * d;
        const T inv_det = has_ring ? T(1) / (a * A00 + d * A01 + f * A02) : T(0);
        const T out[9] = {A00, A01, A02, A01, A11, A12, A02, A12, A22};
        for (int r = 0; r < 9; ++r) ci[9 * v + r] = out[r] * inv_det;
      }
      for (int64_t k = 0; k < S; ++k)
        for (int c = 0; c < 3; ++c) qr[3 * (b * S + k) + c] = q[3 * (b * S + tp.slot_rev[k]) + c];
    }
  });
}

template <class T>
void FusedProduct(const PoseTerms& t, const int64_t* offsets, const int64_t* slot_j, int64_t B,
                  int64_t n, int64_t S, int64_t P, const T* U, T* out) {
  const T* s = t.s.data_ptr<T>();
  const T* q = t.q.data_ptr<T>();
  const T* qr = t.q_rev.data_ptr<T>();
  const T* g = t.g.data_ptr<T>();
  const T* deg = t.deg.data_ptr<T>();
  const T* ci = t.cinv.data_ptr<T>();
  std::vector<T> Z(static_cast<size_t>(B * n * 3 * P));
  // a × b for b the 3×P block at `b` (rows = components), accumulated with sign `sign` into acc.
  auto cross_acc = [P](const T* a, const T* b, T sign, T* acc) {
    for (int64_t p = 0; p < P; ++p) {
      const T b0 = b[p], b1 = b[P + p], b2 = b[2 * P + p];
      acc[p] += sign * (a[1] * b2 - a[2] * b1);
      acc[P + p] += sign * (a[2] * b0 - a[0] * b2);
      acc[2 * P + p] += sign * (a[0] * b1 - a[1] * b0);
    }
  };
  const int64_t block = 3 * P;
  // Pass 1: out_i = (L U)_i and Z_i = C_i⁻¹ (Bᵀ U)_i with (Bᵀ U)_i = Σ_j q_ij × U_j − g_i × U_i.
  at::parallel_for(0, B * n, 64, [&](int64_t begin, int64_t end) {
    std::vector<T> bt(block);
    for (int64_t v = begin; v < end; ++v) {
      const int64_t b = v / n, i = v % n;
      const T* Ui = U + v * block;
      T* Li = out + v * block;
      for (int64_t c = 0; c < block; ++c) Li[c] = deg[v] * Ui[c];
      std::fill(bt.begin(), bt.end(), T(0));
      cross_acc(g + 3 * v, Ui, T(-1), bt.data());
      for (int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
        const int64_t ks = b * S + k;
        const T* Uj = U + (b * n + slot_j[k]) * block;
        for (int64_t c = 0; c < block; ++c) Li[c] -= s[ks] * Uj[c];
        cross_acc(q + 3 * ks, Uj, T(1), bt.data());
      }
      const T* C = ci + 9 * v;
      T* Zi = Z.data() + v * block;
      for (int r = 0; r < 3; ++r)
        for (int64_t p = 0; p < P; ++p)
          Zi[r * P + p] =
              C[3 * r] * bt[p] + C[3 * r + 1] * bt[P + p] + C[3 * r + 2] * bt[2 * P + p];
    }
  });
  // Pass 2: out_i = 2 (out_i − (B Z)_i) with (B Z)_i = g_i × Z_i − Σ_j q_ji × Z_j.
  at::parallel_for(0, B * n, 64, [&](int64_t begin, int64_t end) {
    std::vector<T> bz(block);
    for (int64_t v = begin; v < end; ++v) {
      const int64_t b = v / n, i = v % n;
      std::fill(bz.begin(), bz.end(), T(0));
      cross_acc(g + 3 * v, Z.data() + v * block, T(1), bz.data());
      for (int64_t k = offsets[i]; k < offsets[i + 1]; ++k) {
        const int64_t ks = b * S + k;
        cross_acc(qr + 3 * ks, Z.data() + (b * n + slot_j[k]) * block, T(-1), bz.data());
      }
      T* o = out + v * block;
      for (int64_t c = 0; c < block; ++c) o[c] = T(2) * (o[c] - bz[c]);
    }
  });
}

class ConstantPoseProduct : public torch::autograd::Function<ConstantPoseProduct> {
 public:
  // U (B, n, 3, P) contiguous; the other tensors are PoseTerms and the topology, all constant.
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& U,
                               const torch::Tensor& s, const torch::Tensor& q,
                               const torch::Tensor& q_rev, const torch::Tensor& g,
                               const torch::Tensor& deg, const torch::Tensor& cinv,
                               const torch::Tensor& offsets, const torch::Tensor& slot_j) {
    ctx->save_for_backward({s, q, q_rev, g, deg, cinv, offsets, slot_j});
    return Run(U, {s, q, q_rev, g, deg, cinv}, offsets, slot_j);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const auto v = ctx->get_saved_variables();
    // H is symmetric: the vector-Jacobian product of U ↦ H U is H applied to the gradient.
    torch::autograd::variable_list out(9);
    out[0] = Run(grad[0].contiguous(), {v[0], v[1], v[2], v[3], v[4], v[5]}, v[6], v[7]);
    return out;
  }
  static torch::Tensor Run(const torch::Tensor& U, const PoseTerms& t, const torch::Tensor& offsets,
                           const torch::Tensor& slot_j) {
    const int64_t B = U.size(0), n = U.size(1), P = U.size(3), S = slot_j.size(0);
    torch::Tensor out = torch::empty_like(U);
    if (U.scalar_type() == torch::kFloat)
      FusedProduct<float>(t, offsets.data_ptr<int64_t>(), slot_j.data_ptr<int64_t>(), B, n, S, P,
                          U.data_ptr<float>(), out.data_ptr<float>());
    else
      FusedProduct<double>(t, offsets.data_ptr<int64_t>(), slot_j.data_ptr<int64_t>(), B, n, S, P,
                           U.data_ptr<double>(), out.data_ptr<double>());
    return out;
  }
};

}  // namespace

torch::Tensor TorchArapHessian::ApplyConstantPose(const torch::Tensor& X_in,
                                                  const torch::Tensor& U_in) const {
  const torch::Tensor X = X_in.detach();
  const auto type = U_in.scalar_type();
  if (!X.device().is_cpu() || (type != torch::kFloat && type != torch::kDouble) ||
      X.scalar_type() != type)
    return Apply(X, U_in);
  const bool batched = X.dim() == 3;
  const int64_t B = batched ? X.size(0) : 1, n = num_vertices_, K = U_in.size(-1);
  const int64_t S = slot_i_.size(0);
  const torch::Tensor Xc = X.reshape({B, n, 3}).contiguous();
  PoseTerms t;
  t.s = torch::empty({B * S}, X.options());
  t.q = torch::empty({B * S, 3}, X.options());
  t.q_rev = torch::empty({B * S, 3}, X.options());
  t.g = torch::empty({B * n, 3}, X.options());
  t.deg = torch::empty({B * n}, X.options());
  t.cinv = torch::empty({B * n, 9}, X.options());
  const Topology topo{ring_offsets_.data_ptr<int64_t>(),
                      slot_j_.data_ptr<int64_t>(),
                      slot_reverse_.data_ptr<int64_t>(),
                      corner_a_.data_ptr<int64_t>(),
                      corner_b_.data_ptr<int64_t>(),
                      corner_d_.data_ptr<int64_t>(),
                      corner_slot1_.data_ptr<int64_t>(),
                      corner_slot2_.data_ptr<int64_t>(),
                      corner_a_.size(0),
                      n,
                      S,
                      weights_,
                      damping_};
  if (type == torch::kFloat)
    ComputePoseTerms<float>(topo, Xc.data_ptr<float>(), B, &t);
  else
    ComputePoseTerms<double>(topo, Xc.data_ptr<double>(), B, &t);
  const torch::Tensor U = U_in.reshape({B, n, 3, K}).contiguous();
  const torch::Tensor HU =
      ConstantPoseProduct::apply(U, t.s, t.q, t.q_rev, t.g, t.deg, t.cinv, ring_offsets_, slot_j_);
  return HU.reshape(U_in.sizes());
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
  torch::Tensor HJ = Apply(X, J).reshape({B, -1, K});
  // A vertex whose clamped weights leave C_i singular but not 0 (one positive edge) makes the
  // exact rotation term 0·∞: NaN (C_i = 0 is exact: see ApplyDamped). Its limit, the damped product
  // at a negligible δ, stands in for the whole product then (about 1% of the seeds of a paper-size
  // Lions-5 run); finite results are kept as they are.
  if (damping_ == 0 && !torch::isfinite(HJ).all().item<bool>())
    HJ = ApplyDamped(X, J, kSingularDamping).reshape({B, -1, K});
  const torch::Tensor Hbar = torch::matmul(J.reshape({B, -1, K}).transpose(1, 2), HJ);
  const torch::Tensor sym = 0.5 * (Hbar + Hbar.transpose(1, 2));
  return batched ? sym : sym.squeeze(0);
}

}  // namespace glass
