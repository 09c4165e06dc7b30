#include "vae/parallel_linear.h"

#include <ATen/Parallel.h>

extern "C" {
void sgemm_(const char* ta, const char* tb, const int* m, const int* n, const int* k,
            const float* alpha, const float* a, const int* lda, const float* b, const int* ldb,
            const float* beta, float* c, const int* ldc);
void dgemm_(const char* ta, const char* tb, const int* m, const int* n, const int* k,
            const double* alpha, const double* a, const int* lda, const double* b, const int* ldb,
            const double* beta, double* c, const int* ldc);
}

namespace glass {

namespace {

// Column blocks of the split products: wide enough for BLAS to reach its speed on 16-48 rows.
constexpr int64_t kBlock = 256;

// Column-major C (m×n, ldc) = op(A) op(B) (BLAS gemm, alpha 1, beta 0).
template <class T>
void Gemm(char ta, char tb, int64_t m, int64_t n, int64_t k, const T* a, int64_t lda, const T* b,
          int64_t ldb, T* c, int64_t ldc) {
  const int M = static_cast<int>(m), N = static_cast<int>(n), Kk = static_cast<int>(k),
            LDA = static_cast<int>(lda), LDB = static_cast<int>(ldb), LDC = static_cast<int>(ldc);
  const T one = 1, zero = 0;
  if constexpr (std::is_same_v<T, float>)
    sgemm_(&ta, &tb, &M, &N, &Kk, &one, a, &LDA, b, &LDB, &zero, c, &LDC);
  else
    dgemm_(&ta, &tb, &M, &N, &Kk, &one, a, &LDA, b, &LDB, &zero, c, &LDC);
}

// Runs f(begin, end) over [0, n) in blocks of kBlock, the blocks spread over torch's threads.
template <class F>
void Blocks(int64_t n, const F& f) {
  const int64_t blocks = (n + kBlock - 1) / kBlock;
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) f(b * kBlock, std::min(n, (b + 1) * kBlock));
  });
}

// Row-major y (R×out) = x (R×in) Wᵀ: column-major yᵀ = W_cmᵀ x_cm, split over out.
template <class T>
void Forward(const T* x, const T* W, T* y, int64_t R, int64_t in, int64_t out) {
  Blocks(out, [&](int64_t o0, int64_t o1) {
    Gemm<T>('T', 'N', o1 - o0, R, in, W + o0 * in, in, x, in, y + o0, out);
  });
}

// dx (R×in) = dy (R×out) W: column-major dxᵀ = W_cm dy_cm, split over in.
template <class T>
void BackwardInput(const T* dy, const T* W, T* dx, int64_t R, int64_t in, int64_t out) {
  Blocks(in, [&](int64_t i0, int64_t i1) {
    Gemm<T>('N', 'N', i1 - i0, R, out, W + i0, in, dy, out, dx + i0, in);
  });
}

// dW (out×in) = dyᵀ x: column-major dWᵀ = x_cm dy_cmᵀ, split over out.
template <class T>
void BackwardWeight(const T* dy, const T* x, T* dW, int64_t R, int64_t in, int64_t out) {
  Blocks(out, [&](int64_t o0, int64_t o1) {
    Gemm<T>('N', 'T', in, o1 - o0, R, x, in, dy + o0, out, dW + o0 * in, in);
  });
}

template <class T>
torch::Tensor RunForward(const torch::Tensor& x, const torch::Tensor& W) {
  const int64_t R = x.size(0), in = x.size(1), out = W.size(0);
  torch::Tensor y = torch::empty({R, out}, x.options());
  if (R > 0) Forward<T>(x.data_ptr<T>(), W.data_ptr<T>(), y.data_ptr<T>(), R, in, out);
  return y;
}

class ParallelLinearFn : public torch::autograd::Function<ParallelLinearFn> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& W) {
    ctx->save_for_backward({x, W});
    return x.scalar_type() == torch::kFloat ? RunForward<float>(x, W) : RunForward<double>(x, W);
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &x = saved[0], &W = saved[1];
    const torch::Tensor dy = grad[0].contiguous();
    const int64_t R = x.size(0), in = x.size(1), out = W.size(0);
    torch::Tensor dx, dW;
    const bool fl = x.scalar_type() == torch::kFloat;
    if (ctx->needs_input_grad(0)) {
      dx = torch::empty_like(x);
      if (fl)
        BackwardInput<float>(dy.data_ptr<float>(), W.data_ptr<float>(), dx.data_ptr<float>(), R, in,
                             out);
      else
        BackwardInput<double>(dy.data_ptr<double>(), W.data_ptr<double>(), dx.data_ptr<double>(), R,
                              in, out);
    }
    if (ctx->needs_input_grad(1)) {
      dW = torch::empty_like(W);
      if (R == 0)
        dW.zero_();
      else if (fl)
        BackwardWeight<float>(dy.data_ptr<float>(), x.data_ptr<float>(), dW.data_ptr<float>(), R,
                              in, out);
      else
        BackwardWeight<double>(dy.data_ptr<double>(), x.data_ptr<double>(), dW.data_ptr<double>(),
                               R, in, out);
    }
    return {dx, dW};
  }
};

}  // namespace

torch::Tensor ParallelLinear(const torch::Tensor& x_in, const torch::Tensor& W,
                             const torch::Tensor& b) {
  const auto type = x_in.scalar_type();
  const bool fast = x_in.device().is_cpu() && W.device().is_cpu() && x_in.dim() == 2 &&
                    (type == torch::kFloat || type == torch::kDouble) && W.scalar_type() == type &&
                    W.is_contiguous() && x_in.size(1) < (int64_t{1} << 31) &&
                    W.size(0) < (int64_t{1} << 31);
  if (!fast) return torch::nn::functional::linear(x_in, W, b);
  const torch::Tensor y = ParallelLinearFn::apply(x_in.contiguous(), W);
  return b.defined() ? y + b : y;
}

}  // namespace glass
