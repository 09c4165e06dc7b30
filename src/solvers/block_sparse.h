// Assembly of symmetric sparse matrices made of dense per-element 3×3-block contributions (FEM
// style), with the sparsity pattern and the scatter offsets computed once and reused.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

namespace glass {

class BlockSparseAssembler {
 public:
  BlockSparseAssembler() = default;
  // elements[e]: the vertices of element e (any order, no repeats). block_of_vertex[v]: the block
  // row/column of vertex v, or -1 if v's degrees of freedom are eliminated (fixed); blocks are
  // numbered 0..num_blocks-1. The matrix is 3·num_blocks square, dof 3·block + coordinate, and
  // holds the full symmetric pattern (both triangles).
  BlockSparseAssembler(const std::vector<std::vector<int>>& elements,
                       const std::vector<int>& block_of_vertex, int num_blocks);

  // Sets every stored value to zero (pattern kept).
  void SetZero();
  // Adds the dense 3m×3m contribution `H` of element e (m = its vertex count; local dof 3p + c for
  // its p-th vertex). Rows/columns of eliminated vertices are skipped. Elements may be added
  // concurrently only if no two touch the same block pair; glass adds them serially.
  void Add(int e, const Eigen::Ref<const Eigen::MatrixXd>& H);

  const Eigen::SparseMatrix<double>& matrix() const { return matrix_; }
  Eigen::SparseMatrix<double>& matrix() { return matrix_; }

 private:
  std::vector<std::vector<int>> elements_;
  std::vector<int> block_of_vertex_;
  // For element e, local pair (p, q) and column coordinate b: value index of entry
  // (3·block(p), 3·block(q) + b); rows +1, +2 follow. -1 where either vertex is eliminated.
  std::vector<std::vector<int>> offsets_;
  Eigen::SparseMatrix<double> matrix_;
};

}  // namespace glass
