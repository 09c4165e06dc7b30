#include "solvers/block_sparse.h"

#include <algorithm>
#include <cassert>

namespace glass {

BlockSparseAssembler::BlockSparseAssembler(const std::vector<std::vector<int>>& elements,
                                           const std::vector<int>& block_of_vertex, int num_blocks)
    : elements_(elements), block_of_vertex_(block_of_vertex) {
  // Block pattern: the set of (row block, col block) pairs touched by any element.
  std::vector<std::vector<int>> col_blocks(num_blocks);
  for (const auto& el : elements_)
    for (int p : el) {
      const int r = block_of_vertex_[p];
      if (r < 0) continue;
      for (int q : el) {
        const int c = block_of_vertex_[q];
        if (c >= 0) col_blocks[c].push_back(r);
      }
    }
  std::vector<int> outer(3 * num_blocks + 1, 0);
  for (int c = 0; c < num_blocks; ++c) {
    auto& rows = col_blocks[c];
    std::sort(rows.begin(), rows.end());
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    for (int b = 0; b < 3; ++b)
      outer[3 * c + b + 1] = outer[3 * c + b] + 3 * static_cast<int>(rows.size());
  }
  const int n = 3 * num_blocks;
  matrix_.resize(n, n);
  matrix_.resizeNonZeros(outer.back());
  std::copy(outer.begin(), outer.end(), matrix_.outerIndexPtr());
  int* inner = matrix_.innerIndexPtr();
  for (int c = 0; c < num_blocks; ++c)
    for (int b = 0; b < 3; ++b) {
      int k = outer[3 * c + b];
      for (int r : col_blocks[c])
        for (int a = 0; a < 3; ++a) inner[k++] = 3 * r + a;
    }
  SetZero();

  offsets_.resize(elements_.size());
  for (size_t e = 0; e < elements_.size(); ++e) {
    const auto& el = elements_[e];
    const int m = static_cast<int>(el.size());
    auto& off = offsets_[e];
    off.assign(3 * m * m, -1);
    for (int q = 0; q < m; ++q) {
      const int c = block_of_vertex_[el[q]];
      if (c < 0) continue;
      const auto& rows = col_blocks[c];
      for (int p = 0; p < m; ++p) {
        const int r = block_of_vertex_[el[p]];
        if (r < 0) continue;
        const int pos =
            static_cast<int>(std::lower_bound(rows.begin(), rows.end(), r) - rows.begin());
        for (int b = 0; b < 3; ++b) off[3 * (p * m + q) + b] = outer[3 * c + b] + 3 * pos;
      }
    }
  }
}

void BlockSparseAssembler::SetZero() {
  std::fill(matrix_.valuePtr(), matrix_.valuePtr() + matrix_.nonZeros(), 0.0);
}

void BlockSparseAssembler::Add(int e, const Eigen::Ref<const Eigen::MatrixXd>& H) {
  const auto& off = offsets_[e];
  const int m = static_cast<int>(elements_[e].size());
  assert(H.rows() == 3 * m && H.cols() == 3 * m);
  double* values = matrix_.valuePtr();
  for (int q = 0; q < m; ++q)
    for (int p = 0; p < m; ++p) {
      const int* o = &off[3 * (p * m + q)];
      if (o[0] < 0) continue;
      for (int b = 0; b < 3; ++b) {
        double* col = values + o[b];
        for (int a = 0; a < 3; ++a) col[a] += H(3 * p + a, 3 * q + b);
      }
    }
}

}  // namespace glass
