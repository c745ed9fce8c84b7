#include "nn/kernels/conv2d_gemm.h"

#include <algorithm>

#include "nn/kernels/bf16_weights.h"
#include "nn/kernels/gemm.h"
#include "nn/kernels/im2col.h"
#include "nn/kernels/image_group.h"
#include "nn/kernels/weight_grad_reduce.h"

namespace transteleop {

namespace {
ConvGeometry geometry(const ConvParams& L, const Shape& xs, const Shape& ys) {
  return {xs[1], xs[2], xs[3], L.kernel, L.stride, L.padding, ys[2], ys[3]};
}
}  // namespace

Bf16Operands gemm_forward_weights(ExecContext& ctx, const Tensor& W, ConvGemmState* s) {
  if (ctx.bf16) refresh_bf16_copy(ctx, W, &s->W_bf16);
  s->has_bf16 = ctx.bf16;
  return {ctx.bf16 ? s->W_bf16.data() : nullptr, nullptr};
}

Bf16Operands gemm_backward_weights(const ExecContext& ctx, const ConvGemmState* s) {
  const bool pre = ctx.bf16 && s && s->has_bf16;
  return {pre ? s->W_bf16.data() : nullptr, nullptr};
}

void add_channel_bias(const Tensor& b, int C, int64_t count, int64_t ld, float* y) {
  for (int o = 0; o < C; ++o)
    for (int64_t p = 0; p < count; ++p) y[o * ld + p] += b[o];
}

void add_channel_sums(const float* dy, int C, int64_t count, int64_t ld, float* db) {
  for (int o = 0; o < C; ++o)
    for (int64_t p = 0; p < count; ++p) db[o] += dy[o * ld + p];
}

void conv2d_gemm_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y, ConvGemmState* s) {
  const Bf16Operands w16 = gemm_forward_weights(ctx, L.W, s);
  const Shape xs = x.shape(), ys = y->shape();
  const ConvGeometry geo = geometry(L, xs, ys);
  const int64_t K = geo.rows(), hw = geo.cols(), x_img = int64_t(xs[1]) * xs[2] * xs[3];
  ctx.pool->parallel_for(ys[0], [&](int64_t n0, int64_t n1, int t) {
    const int g_max = image_group_size(hw, n1 - n0);
    Tensor& col = ctx.scratch(t, 0);
    Tensor& out = ctx.scratch(t, 1);
    const int tile = im2col_tile_rows(geo), OW = geo.out_width;
    col.resize({int(K), int(g_max > 1 ? g_max * hw : int64_t(tile) * OW)});
    if (g_max > 1) out.resize({L.out_channels, int(g_max * hw)});
    for (int64_t n = n0; n < n1; n += g_max) {
      const int g = static_cast<int>(std::min<int64_t>(g_max, n1 - n));
      const int64_t cols = g * hw;
      if (g == 1) {
        // y_n[:, rows r0..r1) (Cout, ct) = W (Cout, K) * col (K, ct), ct = (r1 - r0) * OW
        float* yn = y->data() + n * L.out_channels * hw;
        for (int r0 = 0; r0 < geo.out_height; r0 += tile) {
          const int r1 = std::min(geo.out_height, r0 + tile);
          const int64_t ct = int64_t(r1 - r0) * OW;
          im2col_rows(geo, x.data() + n * x_img, r0, r1, col.data(), ct);
          GemmArgs a;
          a.m = L.out_channels, a.n = ct, a.k = K, a.lda = K, a.ldb = ct, a.ldc = hw;
          gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, a, L.W.data(), col.data(), yn + int64_t(r0) * OW, w16);
        }
        if (L.has_bias) add_channel_bias(L.b, L.out_channels, hw, hw, yn);
        continue;
      }
      // A group of g > 1 images: y_group (Cout, g*hw) = W (Cout, K) * col (K, g*hw), then
      // scattered back to the images.
      for (int k = 0; k < g; ++k) im2col(geo, x.data() + (n + k) * x_img, col.data() + k * hw, cols);
      GemmArgs a;
      a.m = L.out_channels, a.n = cols, a.k = K, a.lda = K, a.ldb = cols, a.ldc = cols;
      gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, a, L.W.data(), col.data(), out.data(), w16);
      scatter_images(out.data(), int(n), g, L.out_channels, hw, y->data());
      if (L.has_bias)
        for (int k = 0; k < g; ++k)
          add_channel_bias(L.b, L.out_channels, hw, hw, y->data() + (n + k) * L.out_channels * hw);
    }
  });
}

void conv2d_gemm_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                          const ConvGemmState* s, ConvGrads G, Tensor* dx) {
  const Bf16Operands w16 = gemm_backward_weights(ctx, s);
  const Shape xs = x.shape(), ys = dy.shape();
  const ConvGeometry geo = geometry(L, xs, ys);
  const int64_t K = geo.rows(), hw = geo.cols(), x_img = int64_t(xs[1]) * xs[2] * xs[3];
  const int Cout = L.out_channels;
  if (dx) dx->resize(xs);  // each thread zeroes its own images just before col2im
  WeightGradReduce reduce(ctx, L.W.size(), L.has_bias ? Cout : 0);
  ctx.pool->parallel_for(ys[0], [&](int64_t n0, int64_t n1, int t) {
    const int g_max = image_group_size(hw, n1 - n0);
    Tensor& col = ctx.scratch(t, 0);
    Tensor& dyg = ctx.scratch(t, 1);
    const int tile = im2col_tile_rows(geo), OW = geo.out_width;
    col.resize({int(K), int(g_max > 1 ? g_max * hw : int64_t(tile) * OW)});
    if (g_max > 1) dyg.resize({Cout, int(g_max * hw)});
    float* dW_t = reduce.weight_part(t);
    float* db_t = reduce.bias_part(t);
    for (int64_t n = n0; n < n1; n += g_max) {
      const int g = static_cast<int>(std::min<int64_t>(g_max, n1 - n));
      const int64_t cols = g * hw;
      if (g == 1) {
        // Per row tile: dW += dy_t (Cout, ct) * col_t^T;  dcol_t = W^T dy_t, added back to dx_n.
        const float* dyn = dy.data() + n * Cout * hw;
        float* dxn = dx ? dx->data() + n * x_img : nullptr;
        if (dxn) std::fill(dxn, dxn + x_img, 0.f);
        for (int r0 = 0; r0 < geo.out_height; r0 += tile) {
          const int r1 = std::min(geo.out_height, r0 + tile);
          const int64_t ct = int64_t(r1 - r0) * OW;
          const float* dyt = dyn + int64_t(r0) * OW;
          im2col_rows(geo, x.data() + n * x_img, r0, r1, col.data(), ct);
          GemmArgs a;
          a.trans_b = true, a.m = Cout, a.n = K, a.k = ct, a.lda = hw, a.ldb = ct, a.ldc = K;
          a.beta = reduce.beta_for(t);
          gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, a, dyt, col.data(), dW_t);
          if (db_t) add_channel_sums(dyt, Cout, ct, hw, db_t);
          if (dxn) {
            GemmArgs d;
            d.trans_a = true, d.m = K, d.n = ct, d.k = Cout, d.lda = K, d.ldb = hw, d.ldc = ct;
            gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, d, L.W.data(), dyt, col.data(), w16);
            col2im_add_rows(geo, col.data(), ct, r0, r1, dxn);
          }
        }
        continue;
      }
      for (int k = 0; k < g; ++k) im2col(geo, x.data() + (n + k) * x_img, col.data() + k * hw, cols);
      // A group of g > 1 images, their dy gathered into dyg (Cout, g*hw).
      gather_images(dy.data(), int(n), g, Cout, hw, dyg.data());
      const float* dyp = dyg.data();
      // dW (Cout, K) += dy (Cout, cols) * col^T (cols, K)
      GemmArgs a;
      a.trans_b = true, a.m = Cout, a.n = K, a.k = cols, a.lda = cols, a.ldb = cols, a.ldc = K;
      a.beta = reduce.beta_for(t);
      gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, a, dyp, col.data(), dW_t);
      if (db_t) add_channel_sums(dyp, Cout, cols, cols, db_t);
      if (dx) {
        // dcol (K, cols) = W^T (K, Cout) * dy (Cout, cols), then scattered back to the pixels.
        GemmArgs d;
        d.trans_a = true, d.m = K, d.n = cols, d.k = Cout, d.lda = K, d.ldb = cols, d.ldc = cols;
        gemm(ctx.workspace(t).gemm_bf16, true, ctx.bf16, d, L.W.data(), dyp, col.data(), w16);
        for (int k = 0; k < g; ++k) {
          float* dxn = dx->data() + (n + k) * x_img;
          std::fill(dxn, dxn + x_img, 0.f);
          col2im_add(geo, col.data() + k * hw, cols, dxn);
        }
      }
    }
  });
  reduce.add_into(&G.dW, L.has_bias ? &G.db : nullptr);
}

}  // namespace transteleop
