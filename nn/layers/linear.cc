#include "nn/layers/linear.h"

#include <type_traits>

#include "nn/kernels/bf16_weights.h"
#include "nn/kernels/gemm.h"

namespace transteleop {

template <typename T>
LinearT<T>::LinearT(int in, int out, bool bias) : in_features(in), out_features(out), has_bias(bias) {
  TT_CHECK(in > 0 && out > 0, "bad linear config ", in, " -> ", out);
  W.resize_zero({out, in});
  if (bias) b.resize_zero({out});
}

template <typename T>
std::vector<ParamRefT<T>> LinearT<T>::params() {
  std::vector<ParamRefT<T>> p{{"weight", &W, &dW}};
  if (has_bias) p.push_back({"bias", &b, &db});
  return p;
}

// Threads split the output features (forward, dW) or the input features (dx), so no thread
// needs another's partial sums. Rows of the batch stay together: N is small (32).
template <typename T>
void LinearT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
  TT_CHECK(x.rank() == 2 && x.dim(1) == in_features, "linear input ", x.shape(), " expected (N, ",
           in_features, ")");
  const int N = x.dim(0);
  y->resize({N, out_features});
  c->x = &x;
  const bool fast = ctx.fast && std::is_same_v<T, float>;
  const bool bf16 = fast && ctx.bf16;
  if constexpr (std::is_same_v<T, float>) {
    if (bf16) refresh_bf16_copy(ctx, W, &c->W_bf16);
  }
  ctx.pool->parallel_for(out_features, [&](int64_t o0, int64_t o1, int t) {
    // y[:, o0:o1] = x (N, in) * W[o0:o1]^T
    GemmArgs a;
    a.trans_b = true, a.m = N, a.n = o1 - o0, a.k = in_features;
    a.lda = in_features, a.ldb = in_features, a.ldc = out_features;
    gemm(ctx.workspace(t).gemm_bf16, fast, ctx.bf16, a, x.data(), W.data() + o0 * in_features, y->data() + o0,
         Bf16Operands{nullptr, bf16 ? c->W_bf16.data() + o0 * in_features : nullptr});
    if (has_bias)
      for (int n = 0; n < N; ++n)
        for (int64_t o = o0; o < o1; ++o) (*y)[int64_t(n) * out_features + o] += b[o];
  }, 16);
}

template <typename T>
void LinearT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) {
  const TensorT<T>& x = *c.x;
  const int N = x.dim(0);
  TT_CHECK(dy.shape() == Shape({N, out_features}), "linear backward: dy ", dy.shape(),
           " expected (", N, ", ", out_features, ")");
  ensure_grad(W, &dW);
  if (has_bias) ensure_grad(b, &db);
  const bool fast = ctx.fast && std::is_same_v<T, float>;
  ctx.pool->parallel_for(out_features, [&](int64_t o0, int64_t o1, int t) {
    // dW[o0:o1] (rows, in) += dy[:, o0:o1]^T (rows, N) * x (N, in)
    GemmArgs a;
    a.trans_a = true, a.m = o1 - o0, a.n = in_features, a.k = N;
    a.lda = out_features, a.ldb = in_features, a.ldc = in_features, a.beta = 1.f;
    gemm(ctx.workspace(t).gemm_bf16, fast, ctx.bf16, a, dy.data() + o0, x.data(), dW.data() + o0 * in_features);
    if (has_bias)
      for (int n = 0; n < N; ++n)
        for (int64_t o = o0; o < o1; ++o) db[o] += dy[int64_t(n) * out_features + o];
  }, 16);
  if (!dx) return;
  dx->resize(x.shape());
  ctx.pool->parallel_for(in_features, [&](int64_t i0, int64_t i1, int t) {
    // dx[:, i0:i1] = dy (N, out) * W[:, i0:i1] (out, cols)
    GemmArgs a;
    a.m = N, a.n = i1 - i0, a.k = out_features;
    a.lda = out_features, a.ldb = in_features, a.ldc = in_features;
    gemm(ctx.workspace(t).gemm_bf16, fast, ctx.bf16, a, dy.data(), W.data() + i0, dx->data() + i0,
         Bf16Operands{nullptr, fast && ctx.bf16 ? c.W_bf16.data() + i0 : nullptr});
  }, 16);
}

template struct LinearT<float>;
template struct LinearT<double>;

}  // namespace transteleop
