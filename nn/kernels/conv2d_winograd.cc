#include "nn/kernels/conv2d_winograd.h"

#include <cstdint>

#include "nn/kernels/conv_primitive_backend.h"
#include "nn/kernels/winograd.h"

namespace transteleop {

namespace {
// tile: 2 or 3, or 0 = winograd_tile_for's choice.
WinogradGeometry winograd_geometry(const ConvParams& L, const Shape& xs, int tile) {
  WinogradGeometry g;
  g.channels = xs[1], g.height = xs[2], g.width = xs[3], g.out_channels = L.out_channels, g.pad = L.padding;
  g.m = tile ? tile : winograd_tile_for(g.out_height(), g.out_width());
  return g;
}
}  // namespace

bool conv2d_winograd_supports(const ConvParams& L) { return L.kernel == 3 && L.stride == 1; }

void conv2d_winograd_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y, int tile,
                             ConvWinogradState* s) {
  TT_CHECK(conv2d_winograd_supports(L), "conv2d_winograd_forward: 3x3 stride-1 convs only");
  const WinogradGeometry g = winograd_geometry(L, x.shape(), tile);
  const int n = x.dim(0), threads = ctx.pool->num_threads();
  if (int64_t(s->W.size()) < g.weights_size()) s->W.resize(g.weights_size());
  // Frozen weights (inference) are transformed once, at the first forward of this tile size.
  const bool transform = !(ctx.frozen_weights && s->tile == g.m);
  s->tile = g.m;
  if (int64_t(s->V.size()) < winograd_v_size(g, n)) s->V.resize(winograd_v_size(g, n));
  float* V = s->V.data();
  Tensor& M = ctx.shared_scratch(1);
  M.resize({int(winograd_m_size(g, n))});
  if (transform)
    ctx.pool->parallel_for(L.out_channels, [&](int64_t o0, int64_t o1, int) {
      winograd_transform_weights(g, L.W.data(), s->W.data(), int(o0), int(o1));
    });
  ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int t) {
    winograd_input_transform(ctx.workspace(t).winograd, g, n, x.data(), V, int(n0), int(n1));
  });
  ctx.pool->parallel_for(winograd_product_items(g, threads), [&](int64_t i0, int64_t i1, int) {
    winograd_forward_products(g, n, V, s->W.data(), M.data(), threads, int(i0), int(i1));
  });
  ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int t) {
    winograd_output_transform(ctx.workspace(t).winograd, g, n, M.data(), y->data(), int(n0), int(n1));
  });
  const Shape& ys = y->shape();
  add_bias(ctx, L, n, int64_t(ys[2]) * ys[3], y->data());
}

// The input tiles V are the forward's (1.56x the padded input for F(3x3, 3x3)), kept rather than
// transposed and transformed again. The products see the whole batch, so dU is one array: no
// per-thread parts to hold and sum.
void conv2d_winograd_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                              const ConvWinogradState& s, ConvGrads G, Tensor* dx) {
  TT_CHECK(s.tile == 2 || s.tile == 3, "conv backward on the Winograd path without its forward");
  const WinogradGeometry g = winograd_geometry(L, x.shape(), s.tile);  // the forward's tile
  const int n = x.dim(0), threads = ctx.pool->num_threads();
  TT_CHECK(int64_t(s.V.size()) >= winograd_v_size(g, n), "conv backward: the Winograd forward's tiles are missing");
  Tensor& dV = ctx.shared_scratch(0);
  Tensor& dM = ctx.shared_scratch(1);
  Tensor& dU = ctx.shared_scratch(2);
  if (dx) dV.resize({int(winograd_v_size(g, n))});
  dM.resize({int(winograd_m_size(g, n))});
  dU.resize({int(g.weights_size())});
  ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int t) {
    winograd_output_adjoint(ctx.workspace(t).winograd, g, n, dy.data(), dM.data(), int(n0), int(n1));
  });
  ctx.pool->parallel_for(winograd_product_items(g, threads), [&](int64_t i0, int64_t i1, int t) {
    winograd_backward_products(ctx.workspace(t).winograd, g, n, s.V.data(), dM.data(), s.W.data(), dU.data(), dx ? dV.data() : nullptr,
                               threads, int(i0), int(i1));
  });
  if (dx) {
    dx->resize(x.shape());
    ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int t) {
      winograd_input_adjoint(ctx.workspace(t).winograd, g, n, dV.data(), dx->data(), int(n0), int(n1));
    });
  }
  ctx.pool->parallel_for(L.out_channels, [&](int64_t o0, int64_t o1, int) {
    winograd_weight_grad(g, dU.data(), G.dW.data(), int(o0), int(o1));
  });
  add_bias_grad(ctx, L, n, int64_t(dy.dim(2)) * dy.dim(3), dy.data(), &G.db);
}

}  // namespace transteleop
