#include "nn/kernels/conv_transpose2d_gemm.h"

#include <algorithm>
#include <cstdint>

#include "nn/kernels/gemm.h"
#include "nn/kernels/im2col.h"
#include "nn/kernels/image_group.h"
#include "nn/kernels/weight_grad_reduce.h"

namespace transteleop {

namespace {
// The convolution whose adjoint this layer is: it maps y (Cout, OH, OW) to x (Cin, H, W).
ConvGeometry adjoint_geometry(const ConvParams& L, const Shape& xs, const Shape& ys) {
  return {ys[1], ys[2], ys[3], L.kernel, L.stride, L.padding, xs[2], xs[3]};
}
}  // namespace

void conv_transpose2d_gemm_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y,
                                   ConvGemmState* s) {
  const Bf16Operands w16 = gemm_forward_weights(ctx, L.W, s);
  const Shape xs = x.shape(), ys = y->shape();
  const ConvGeometry geo = adjoint_geometry(L, xs, ys);
  const int64_t R = geo.rows(), hw = geo.cols(), y_img = int64_t(ys[1]) * ys[2] * ys[3];
  const int64_t ohw = int64_t(ys[2]) * ys[3];
  const int Cin = L.in_channels;
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int t) {
    const int g_max = image_group_size(hw, n1 - n0);
    Tensor& col = ctx.scratch(t, 0);
    Tensor& xg = ctx.scratch(t, 1);
    col.resize({int(R), int(g_max * hw)});
    if (g_max > 1) xg.resize({Cin, int(g_max * hw)});
    for (int64_t n = n0; n < n1; n += g_max) {
      const int g = static_cast<int>(std::min<int64_t>(g_max, n1 - n));
      const int64_t cols = g * hw;
      const float* xp = x.data() + n * Cin * hw;
      if (g > 1) {
        gather_images(x.data(), int(n), g, Cin, hw, xg.data());
        xp = xg.data();
      }
      GemmArgs a;
      a.trans_a = true, a.m = R, a.n = cols, a.k = Cin, a.lda = R, a.ldb = cols, a.ldc = cols;
      gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, a, L.W.data(), xp, col.data(), w16);
      for (int k = 0; k < g; ++k) {
        float* yn = y->data() + (n + k) * y_img;
        std::fill(yn, yn + y_img, 0.f);  // zeroed by the thread that owns the image
        col2im_add(geo, col.data() + k * hw, cols, yn);
        if (L.has_bias) add_channel_bias(L.b, ys[1], ohw, ohw, yn);
      }
    }
  });
}

void conv_transpose2d_gemm_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                                    const ConvGemmState* s, ConvGrads G, Tensor* dx) {
  const Bf16Operands w16 = gemm_backward_weights(ctx, s);
  const Shape xs = x.shape(), ys = dy.shape();
  const ConvGeometry geo = adjoint_geometry(L, xs, ys);
  const int64_t R = geo.rows(), hw = geo.cols(), y_img = int64_t(ys[1]) * ys[2] * ys[3];
  const int64_t ohw = int64_t(ys[2]) * ys[3];
  const int Cin = L.in_channels, Cout = L.out_channels;
  if (dx) dx->resize(xs);
  WeightGradReduce reduce(ctx, L.W.size(), L.has_bias ? Cout : 0);
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int t) {
    const int g_max = image_group_size(hw, n1 - n0);
    Tensor& col = ctx.scratch(t, 0);
    Tensor& buf = ctx.scratch(t, 1);  // (Cin, cols): gathered x, then dx of the group
    col.resize({int(R), int(g_max * hw)});
    buf.resize({Cin, int(g_max * hw)});
    float* dW_t = reduce.weight_part(t);
    float* db_t = reduce.bias_part(t);
    for (int64_t n = n0; n < n1; n += g_max) {
      const int g = static_cast<int>(std::min<int64_t>(g_max, n1 - n));
      const int64_t cols = g * hw;
      for (int k = 0; k < g; ++k) {
        const float* dyn = dy.data() + (n + k) * y_img;
        im2col(geo, dyn, col.data() + k * hw, cols);
        if (db_t) add_channel_sums(dyn, Cout, ohw, ohw, db_t);
      }
      gather_images(x.data(), int(n), g, Cin, hw, buf.data());
      // dW (Cin, R) += x (Cin, cols) * col^T (cols, R)
      GemmArgs a;
      a.trans_b = true, a.m = Cin, a.n = R, a.k = cols, a.lda = cols, a.ldb = cols, a.ldc = R;
      a.beta = reduce.beta_for(t);
      gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, a, buf.data(), col.data(), dW_t);
      if (dx) {
        // dx (Cin, cols) = W (Cin, R) * col (R, cols)
        GemmArgs d;
        d.m = Cin, d.n = cols, d.k = R, d.lda = R, d.ldb = cols, d.ldc = cols;
        gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, d, L.W.data(), col.data(), buf.data(), w16);
        scatter_images(buf.data(), int(n), g, Cin, hw, dx->data());
      }
    }
  });
  reduce.add_into(&G.dW, L.has_bias ? &G.db : nullptr);
}

}  // namespace transteleop
