#include "nn/kernels/conv2d_direct.h"

#include <algorithm>
#include <cstdint>

#include "nn/kernels/direct_conv.h"
#include "nn/kernels/weight_grad_reduce.h"

namespace transteleop {

#if defined(TT_HAVE_DIRECT_CONV)
bool conv2d_direct_available() { return true; }

bool conv2d_direct_supports(const ConvParams& L) { return L.stride == 1 && L.padding == 0; }

void conv2d_direct_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y) {
  TT_CHECK(conv2d_direct_supports(L), "conv2d_direct_forward: stride 1, no padding only");
  const Shape xs = x.shape(), ys = y->shape();
  const DirectConvGeometry g{xs[1], xs[2], xs[3], L.out_channels, L.kernel};
  const int64_t x_img = int64_t(xs[1]) * xs[2] * xs[3], hw = int64_t(ys[2]) * ys[3], y_img = ys[1] * hw;
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int) {
    for (int64_t n = n0; n < n1; ++n) {
      float* yn = y->data() + n * y_img;
      direct_conv_forward(g, x.data() + n * x_img, L.W.data(), yn);
      if (L.has_bias)
        for (int o = 0; o < L.out_channels; ++o)
          for (int64_t p = 0; p < hw; ++p) yn[o * hw + p] += L.b[o];
    }
  });
}

void conv2d_direct_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G,
                            Tensor* dx) {
  TT_CHECK(conv2d_direct_supports(L), "conv2d_direct_backward: stride 1, no padding only");
  const Shape xs = x.shape(), ys = dy.shape();
  const DirectConvGeometry g{xs[1], xs[2], xs[3], L.out_channels, L.kernel};
  const int64_t x_img = int64_t(xs[1]) * xs[2] * xs[3], hw = int64_t(ys[2]) * ys[3], y_img = ys[1] * hw;
  const DirectConvGeometry adj = direct_conv_adjoint(g);
  if (dx) dx->resize(xs);
  // The flipped kernel (made once, read by every thread) sits in thread 0's scratch slot 1.
  Tensor& Wt = ctx.scratch(0, 1);
  if (dx) {
    Wt.resize({int(L.W.size())});
    direct_conv_flip_weights(g, L.W.data(), Wt.data());
  }
  WeightGradReduce reduce(ctx, L.W.size(), L.has_bias ? L.out_channels : 0);
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int t) {
    float* dW_t = reduce.weight_part(t);
    float* db_t = reduce.bias_part(t);
    reduce.beta_for(t);
    std::fill(dW_t, dW_t + L.W.size(), 0.f);
    Tensor& dyp = ctx.scratch(t, 0);  // (O, OH + 2k - 2, OW + 2k - 2)
    if (dx) dyp.resize({adj.channels, adj.height, adj.width});
    for (int64_t n = n0; n < n1; ++n) {
      const float* dyn = dy.data() + n * y_img;
      direct_conv_backward_weights(g, x.data() + n * x_img, dyn, dW_t);
      if (db_t)
        for (int o = 0; o < L.out_channels; ++o)
          for (int64_t p = 0; p < hw; ++p) db_t[o] += dyn[o * hw + p];
      if (dx) {
        direct_conv_pad(g, dyn, dyp.data());
        direct_conv_forward(adj, dyp.data(), Wt.data(), dx->data() + n * x_img);
      }
    }
  });
  reduce.add_into(&G.dW, L.has_bias ? &G.db : nullptr);
}
#else
bool conv2d_direct_available() { return false; }
bool conv2d_direct_supports(const ConvParams&) { return false; }
void conv2d_direct_forward(ExecContext&, const ConvParams&, const Tensor&, Tensor*) {
  TT_CHECK(false, "conv2d_direct_forward: this build has no direct loops (AVX-512 or AVX2 + FMA)");
}
void conv2d_direct_backward(ExecContext&, const ConvParams&, const Tensor&, const Tensor&, ConvGrads, Tensor*) {
  TT_CHECK(false, "conv2d_direct_backward: this build has no direct loops (AVX-512 or AVX2 + FMA)");
}
#endif

bool conv2d_direct_preferred(const ConvParams& L) {
  return conv2d_direct_supports(L) && L.out_channels < 16 && L.out_channels <= L.in_channels;
}

}  // namespace transteleop
