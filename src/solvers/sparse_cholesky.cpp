#include "solvers/sparse_cholesky.h"

#include <cholmod.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

namespace glass {

struct SparseCholesky::Impl {
  cholmod_common common;
  cholmod_factor* L = nullptr;
  cholmod_dense* X = nullptr;  // solve workspaces, reused between calls
  cholmod_dense* Y = nullptr;
  cholmod_dense* E = nullptr;
  std::vector<int> outer, inner;  // pattern of the analysed matrix
  int n = 0;
  bool factorized = false;
  int analyses = 0;

  Impl(CholeskyMethod method, CholeskyOrdering ordering) {
    cholmod_start(&common);
    common.print = 0;
    // LLᵀ also for simplicial factors: an LDLᵀ factorisation would silently succeed on
    // indefinite matrices.
    common.final_ll = 1;
    common.error_handler = nullptr;  // errors come back as statuses, not printed
    switch (method) {
      case CholeskyMethod::kAuto:
        common.supernodal = CHOLMOD_AUTO;
        break;
      case CholeskyMethod::kSimplicial:
        common.supernodal = CHOLMOD_SIMPLICIAL;
        break;
      case CholeskyMethod::kSupernodal:
        common.supernodal = CHOLMOD_SUPERNODAL;
        break;
    }
    if (ordering == CholeskyOrdering::kNestedDissection) {
      common.nmethods = 1;
      common.method[0].ordering = CHOLMOD_METIS;
    }
  }
  ~Impl() {
    if (L) cholmod_free_factor(&L, &common);
    if (X) cholmod_free_dense(&X, &common);
    if (Y) cholmod_free_dense(&Y, &common);
    if (E) cholmod_free_dense(&E, &common);
    cholmod_finish(&common);
  }
};

namespace {

// Column (in the original ordering) of the first pivot with L_jj² ≤ 1e-13·|A_jj|, or -1.
int TinyPivot(const cholmod_factor* L, const Eigen::SparseMatrix<double>& A) {
  const Eigen::VectorXd diag = A.diagonal();
  const int* perm = static_cast<const int*>(L->Perm);
  const double* x = static_cast<const double*>(L->x);
  auto check = [&](int k, double ljj) {
    const int j = perm ? perm[k] : k;
    return ljj * ljj <= 1e-13 * std::abs(diag(j)) ? j : -1;
  };
  if (L->is_super) {
    const int* super = static_cast<const int*>(L->super);
    const int* pi = static_cast<const int*>(L->pi);
    const int* px = static_cast<const int*>(L->px);
    for (size_t sn = 0; sn < L->nsuper; ++sn) {
      const int k1 = super[sn], k2 = super[sn + 1], nrows = pi[sn + 1] - pi[sn];
      for (int k = k1; k < k2; ++k) {
        const int jj = k - k1;
        const int j = check(k, x[px[sn] + jj * nrows + jj]);
        if (j >= 0) return j;
      }
    }
  } else {
    const int* p = static_cast<const int*>(L->p);
    for (size_t k = 0; k < L->n; ++k) {
      const int j = check(static_cast<int>(k), x[p[k]]);  // diagonal first in each column
      if (j >= 0) return j;
    }
  }
  return -1;
}

}  // namespace

SparseCholesky::SparseCholesky(CholeskyMethod method, CholeskyOrdering ordering)
    : impl_(std::make_unique<Impl>(method, ordering)) {}
SparseCholesky::~SparseCholesky() = default;
SparseCholesky::SparseCholesky(SparseCholesky&&) noexcept = default;
SparseCholesky& SparseCholesky::operator=(SparseCholesky&&) noexcept = default;

Status SparseCholesky::Factorize(const Eigen::SparseMatrix<double>& A_in) {
  Impl& s = *impl_;
  s.factorized = false;
  if (A_in.rows() != A_in.cols())
    return InvalidArgument("sparse Cholesky: matrix is " + std::to_string(A_in.rows()) + "×" +
                           std::to_string(A_in.cols()) + ", not square");
  const Eigen::SparseMatrix<double>* Ap = &A_in;
  Eigen::SparseMatrix<double> compressed;
  if (!A_in.isCompressed()) {
    compressed = A_in;
    compressed.makeCompressed();
    Ap = &compressed;
  }
  const Eigen::SparseMatrix<double>& A = *Ap;
  const int n = static_cast<int>(A.rows());
  const int nnz = static_cast<int>(A.nonZeros());
  for (int k = 0; k < nnz; ++k)
    if (!std::isfinite(A.valuePtr()[k])) {
      return InvalidArgument("sparse Cholesky: matrix has a non-finite entry (" +
                             std::to_string(A.valuePtr()[k]) + ")");
    }

  cholmod_sparse view;
  std::memset(&view, 0, sizeof(view));
  view.nrow = view.ncol = n;
  view.nzmax = nnz;
  view.p = const_cast<int*>(A.outerIndexPtr());
  view.i = const_cast<int*>(A.innerIndexPtr());
  view.x = const_cast<double*>(A.valuePtr());
  view.stype = 1;  // symmetric, upper triangle used, lower ignored
  view.itype = CHOLMOD_INT;
  view.xtype = CHOLMOD_REAL;
  view.dtype = CHOLMOD_DOUBLE;
  view.sorted = 1;
  view.packed = 1;

  const bool same_pattern = s.L && s.n == n && static_cast<int>(s.inner.size()) == nnz &&
                            std::equal(s.outer.begin(), s.outer.end(), A.outerIndexPtr()) &&
                            std::equal(s.inner.begin(), s.inner.end(), A.innerIndexPtr());
  if (!same_pattern) {
    if (s.L) cholmod_free_factor(&s.L, &s.common);
    s.L = cholmod_analyze(&view, &s.common);
    if (!s.L || s.common.status < CHOLMOD_OK)
      return Status(StatusCode::kNumericalError,
                    "sparse Cholesky: symbolic analysis failed (CHOLMOD status " +
                        std::to_string(s.common.status) + ")");
    s.n = n;
    s.outer.assign(A.outerIndexPtr(), A.outerIndexPtr() + n + 1);
    s.inner.assign(A.innerIndexPtr(), A.innerIndexPtr() + nnz);
    ++s.analyses;
  }
  const int ok = cholmod_factorize(&view, s.L, &s.common);
  if (s.common.status == CHOLMOD_NOT_POSDEF || (ok && s.L->minor < s.L->n)) {
    return Status(StatusCode::kNotPositiveDefinite,
                  "sparse Cholesky: matrix is not positive definite (pivot " +
                      std::to_string(s.L->minor) + " of " + std::to_string(n) + " failed)");
  }
  if (!ok || s.common.status < CHOLMOD_OK)
    return Status(StatusCode::kNumericalError,
                  "sparse Cholesky: factorisation failed (CHOLMOD status " +
                      std::to_string(s.common.status) + ")");
  // A singular PSD matrix can factorise with round-off-sized positive pivots: treat pivots
  // L_jj² ≤ 1e-13·|A_jj| as failure (numerically singular).
  const int bad = TinyPivot(s.L, A);
  if (bad >= 0)
    return Status(
        StatusCode::kNotPositiveDefinite,
        "sparse Cholesky: matrix is not positive definite (numerically singular at pivot " +
            std::to_string(bad) + " of " + std::to_string(n) + ")");
  s.factorized = true;
  return Status::Ok();
}

Status SparseCholesky::Solve(const Eigen::MatrixXd& B, Eigen::MatrixXd* X) {
  Impl& s = *impl_;
  if (!s.factorized) return InvalidArgument("sparse Cholesky: Solve before a successful Factorize");
  if (B.rows() != s.n)
    return InvalidArgument("sparse Cholesky: right-hand side has " + std::to_string(B.rows()) +
                           " rows, matrix has " + std::to_string(s.n));
  cholmod_dense b;
  std::memset(&b, 0, sizeof(b));
  b.nrow = B.rows();
  b.ncol = B.cols();
  b.nzmax = B.size();
  b.d = B.rows();
  b.x = const_cast<double*>(B.data());
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  if (!cholmod_solve2(CHOLMOD_A, s.L, &b, nullptr, &s.X, nullptr, &s.Y, &s.E, &s.common))
    return Status(StatusCode::kNumericalError, "sparse Cholesky: solve failed");
  X->resize(B.rows(), B.cols());
  std::memcpy(X->data(), s.X->x, sizeof(double) * B.size());
  return Status::Ok();
}

int SparseCholesky::rows() const { return impl_->n; }
bool SparseCholesky::factorized() const { return impl_->factorized; }
bool SparseCholesky::is_supernodal() const { return impl_->L && impl_->L->is_super; }
long long SparseCholesky::factor_nonzeros() const {
  if (!impl_->L) return 0;
  if (impl_->L->is_super) return static_cast<long long>(impl_->L->xsize);
  return static_cast<long long>(impl_->L->nzmax);
}
int SparseCholesky::analyze_count() const { return impl_->analyses; }

}  // namespace glass
