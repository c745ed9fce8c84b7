#include "nn/layers/conv2d.h"

#include <type_traits>

#include "nn/kernels/bf16_weights.h"
#include "nn/kernels/conv_primitive.h"
#include "nn/kernels/direct_conv.h"
#include "nn/kernels/gemm.h"
#include "nn/kernels/im2col.h"
#include "nn/kernels/image_group.h"
#include "nn/kernels/winograd.h"
#include "nn/layers/conv_primitive_layer.h"
#include "nn/layers/weight_grad_reduce.h"

namespace transteleop {

template <typename T>
Conv2dT<T>::Conv2dT(int cin, int cout, int k, int s, int p, bool bias)
    : in_channels(cin), out_channels(cout), kernel(k), stride(s), padding(p), has_bias(bias) {
  TT_CHECK(cin > 0 && cout > 0 && k > 0 && s > 0 && p >= 0, "bad conv config");
  W.resize_zero({cout, cin, k, k});
  if (bias) b.resize_zero({cout});
}

template <typename T>
Shape Conv2dT<T>::output_shape(const Shape& x) const {
  TT_CHECK(x.rank == 4 && x[1] == in_channels, "conv input ", x, " expected (N, ", in_channels,
           ", H, W)");
  const int oh = (x[2] + 2 * padding - kernel) / stride + 1;
  const int ow = (x[3] + 2 * padding - kernel) / stride + 1;
  TT_CHECK(oh > 0 && ow > 0, "conv input ", x, " too small for kernel ", kernel);
  return {x[0], out_channels, oh, ow};
}

template <typename T>
std::vector<ParamRefT<T>> Conv2dT<T>::params() {
  std::vector<ParamRefT<T>> p{{"weight", &W, &dW}};
  if (has_bias) p.push_back({"bias", &b, &db});
  return p;
}

namespace {

template <typename T>
ConvGeometry geometry(const Conv2dT<T>& L, const Shape& xs, const Shape& ys) {
  return {xs[1], xs[2], xs[3], L.kernel, L.stride, L.padding, ys[2], ys[3]};
}

// Direct loops: the reference the GEMM path is tested against, and the double path.
template <typename T>
void forward_reference(const Conv2dT<T>& L, const TensorT<T>& x, TensorT<T>* y) {
  const Shape xs = x.shape(), ys = y->shape();
  const int k = L.kernel;
  for (int n = 0; n < ys[0]; ++n)
    for (int o = 0; o < ys[1]; ++o)
      for (int oh = 0; oh < ys[2]; ++oh)
        for (int ow = 0; ow < ys[3]; ++ow) {
          T sum = L.has_bias ? L.b[o] : T(0);
          for (int c = 0; c < xs[1]; ++c)
            for (int i = 0; i < k; ++i) {
              const int h = oh * L.stride - L.padding + i;
              if (h < 0 || h >= xs[2]) continue;
              for (int j = 0; j < k; ++j) {
                const int w = ow * L.stride - L.padding + j;
                if (w < 0 || w >= xs[3]) continue;
                sum += L.W[((int64_t(o) * xs[1] + c) * k + i) * k + j] *
                       x[((int64_t(n) * xs[1] + c) * xs[2] + h) * xs[3] + w];
              }
            }
          (*y)[((int64_t(n) * ys[1] + o) * ys[2] + oh) * ys[3] + ow] = sum;
        }
}

template <typename T>
void backward_reference(Conv2dT<T>& L, const TensorT<T>& x, const TensorT<T>& dy, TensorT<T>* dx) {
  const Shape xs = x.shape(), ys = dy.shape();
  const int k = L.kernel;
  if (dx) dx->resize_zero(xs);
  for (int n = 0; n < ys[0]; ++n)
    for (int o = 0; o < ys[1]; ++o)
      for (int oh = 0; oh < ys[2]; ++oh)
        for (int ow = 0; ow < ys[3]; ++ow) {
          const T g = dy[((int64_t(n) * ys[1] + o) * ys[2] + oh) * ys[3] + ow];
          if (L.has_bias) L.db[o] += g;
          for (int c = 0; c < xs[1]; ++c)
            for (int i = 0; i < k; ++i) {
              const int h = oh * L.stride - L.padding + i;
              if (h < 0 || h >= xs[2]) continue;
              for (int j = 0; j < k; ++j) {
                const int w = ow * L.stride - L.padding + j;
                if (w < 0 || w >= xs[3]) continue;
                const int64_t xi = ((int64_t(n) * xs[1] + c) * xs[2] + h) * xs[3] + w;
                const int64_t wi = ((int64_t(o) * xs[1] + c) * k + i) * k + j;
                L.dW[wi] += g * x[xi];
                if (dx) (*dx)[xi] += g * L.W[wi];
              }
            }
        }
}

ConvPrimitiveShape primitive_shape(const Conv2dT<float>& L, const Shape& xs, const Shape& ys,
                                   const ExecContext& ctx) {
  ConvPrimitiveShape s;
  s.bf16 = ctx.bf16;
  s.winograd = ctx.winograd;
  s.n = xs[0], s.in_channels = xs[1], s.in_h = xs[2], s.in_w = xs[3];
  s.out_channels = ys[1], s.out_h = ys[2], s.out_w = ys[3];
  s.kernel = L.kernel, s.stride = L.stride, s.pad = L.padding;
  return s;
}


// Stride-1 unpadded layers with a thin output (fewer than 16 output channels, at most as many as
// input channels: the decoder's 32 -> 1 output conv) take the direct loops, images split across
// threads (faster than the im2col + GEMM path on the output conv, forward and backward; on the
// 1 -> 32 first conv the GEMM path is faster, so thin inputs stay there). bf16 does not apply:
// these are not matrix products.
#if defined(TT_HAVE_DIRECT_CONV)
bool use_direct(const Conv2dT<float>& L) {
  return L.stride == 1 && L.padding == 0 && L.out_channels < 16 && L.out_channels <= L.in_channels;
}

void forward_direct(ExecContext& ctx, const Conv2dT<float>& L, const Tensor& x, Tensor* y) {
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

void backward_direct(ExecContext& ctx, Conv2dT<float>& L, const Tensor& x, const Tensor& dy, Tensor* dx) {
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
  reduce.add_into(&L.dW, L.has_bias ? &L.db : nullptr);
}
#else
bool use_direct(const Conv2dT<float>&) { return false; }
void forward_direct(ExecContext&, const Conv2dT<float>&, const Tensor&, Tensor*) {}
void backward_direct(ExecContext&, Conv2dT<float>&, const Tensor&, const Tensor&, Tensor*) {}
#endif

// im2col + GEMM, images split across threads, small maps grouped g images per product, large
// lowerings (e.g. the 7x7 output conv on 96x96: 1568 x 9216 per image) done in row tiles that
// stay in cache instead of one lowering per image that streams through memory.
void forward_fast(ExecContext& ctx, const Conv2dT<float>& L, const Tensor& x, Tensor* y,
                  Conv2dT<float>::Cache* c) {
  if (ctx.bf16) refresh_bf16_copy(ctx, L.W, &c->W_bf16);
  const Bf16Operands w16{ctx.bf16 ? c->W_bf16.data() : nullptr, nullptr};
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
          gemm(true, ctx.bf16, a, L.W.data(), col.data(), yn + int64_t(r0) * OW, w16);
        }
        if (L.has_bias)
          for (int o = 0; o < L.out_channels; ++o)
            for (int64_t p = 0; p < hw; ++p) yn[o * hw + p] += L.b[o];
        continue;
      }
      for (int k = 0; k < g; ++k) im2col(geo, x.data() + (n + k) * x_img, col.data() + k * hw, cols);
      float* dst = g == 1 ? y->data() + n * L.out_channels * hw : out.data();
      GemmArgs a;
      a.m = L.out_channels, a.n = cols, a.k = K, a.lda = K, a.ldb = cols, a.ldc = cols;
      gemm(true, ctx.bf16, a, L.W.data(), col.data(), dst, w16);
      if (g > 1) scatter_images(out.data(), int(n), g, L.out_channels, hw, y->data());
      if (L.has_bias)
        for (int k = 0; k < g; ++k)
          for (int o = 0; o < L.out_channels; ++o) {
            float* row = y->data() + ((n + k) * L.out_channels + o) * hw;
            for (int64_t p = 0; p < hw; ++p) row[p] += L.b[o];
          }
    }
  });
}

void backward_fast(ExecContext& ctx, Conv2dT<float>& L, const Tensor& x, const Tensor& dy,
                   const Conv2dT<float>::Cache& c, Tensor* dx) {
  const Bf16Operands w16{ctx.bf16 ? c.W_bf16.data() : nullptr, nullptr};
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
          gemm(true, ctx.bf16, a, dyt, col.data(), dW_t);
          if (db_t)
            for (int o = 0; o < Cout; ++o)
              for (int64_t p = 0; p < ct; ++p) db_t[o] += dyt[o * hw + p];
          if (dxn) {
            GemmArgs d;
            d.trans_a = true, d.m = K, d.n = ct, d.k = Cout, d.lda = K, d.ldb = hw, d.ldc = ct;
            gemm(true, ctx.bf16, d, L.W.data(), dyt, col.data(), w16);
            col2im_add_rows(geo, col.data(), ct, r0, r1, dxn);
          }
        }
        continue;
      }
      for (int k = 0; k < g; ++k) im2col(geo, x.data() + (n + k) * x_img, col.data() + k * hw, cols);
      const float* dyp = dy.data() + n * Cout * hw;
      if (g > 1) {
        gather_images(dy.data(), int(n), g, Cout, hw, dyg.data());
        dyp = dyg.data();
      }
      // dW (Cout, K) += dy (Cout, cols) * col^T (cols, K)
      GemmArgs a;
      a.trans_b = true, a.m = Cout, a.n = K, a.k = cols, a.lda = cols, a.ldb = cols, a.ldc = K;
      a.beta = reduce.beta_for(t);
      gemm(true, ctx.bf16, a, dyp, col.data(), dW_t);
      if (db_t)
        for (int o = 0; o < Cout; ++o)
          for (int64_t p = 0; p < cols; ++p) db_t[o] += dyp[o * cols + p];
      if (dx) {
        // dcol (K, cols) = W^T (K, Cout) * dy (Cout, cols), then scattered back to the pixels.
        GemmArgs d;
        d.trans_a = true, d.m = K, d.n = cols, d.k = Cout, d.lda = K, d.ldb = cols, d.ldc = cols;
        gemm(true, ctx.bf16, d, L.W.data(), dyp, col.data(), w16);
        for (int k = 0; k < g; ++k) {
          float* dxn = dx->data() + (n + k) * x_img;
          std::fill(dxn, dxn + x_img, 0.f);
          col2im_add(geo, col.data() + k * hw, cols, dxn);
        }
      }
    }
  });
  reduce.add_into(&L.dW, L.has_bias ? &L.db : nullptr);
}

// fp32 3x3 stride-1 convs with >= 16 channels on both sides (the residual blocks) on our Winograd
// kernels when Winograd is asked for and oneDNN has none on this CPU (below AVX-512).
bool use_our_winograd(const ExecContext& ctx, const Conv2dT<float>& L) {
  return ctx.winograd && !ctx.bf16 && L.kernel == 3 && L.stride == 1 && L.in_channels >= 16 &&
         L.out_channels >= 16 && !conv_winograd_available();
}

// tile: 2 or 3, or 0 = winograd_tile_for's choice.
WinogradGeometry winograd_geometry(const Conv2dT<float>& L, const Shape& xs, int tile) {
  WinogradGeometry g;
  g.channels = xs[1], g.height = xs[2], g.width = xs[3], g.out_channels = L.out_channels, g.pad = L.padding;
  g.m = tile ? tile : winograd_tile_for(g.out_height(), g.out_width());
  return g;
}

// Phases over the pool (winograd.h): the weights transformed (split over output channels), the
// input tiles (over images) into V, kept in the cache for the backward, the products (over
// coordinates) into the shared M, the outputs (over images).
void forward_winograd(ExecContext& ctx, const Conv2dT<float>& L, const Tensor& x, Tensor* y,
                      Conv2dT<float>::Cache* c) {
  const WinogradGeometry g = winograd_geometry(L, x.shape(), ctx.winograd_tile);
  const int n = x.dim(0), threads = ctx.pool->num_threads();
  if (int64_t(c->W_wino.size()) < g.weights_size()) c->W_wino.resize(g.weights_size());
  c->W_wino_tile = g.m;
  if (int64_t(c->V_wino.size()) < winograd_v_size(g, n)) c->V_wino.resize(winograd_v_size(g, n));
  float* V = c->V_wino.data();
  Tensor& M = ctx.shared_scratch(1);
  M.resize({int(winograd_m_size(g, n))});
  ctx.pool->parallel_for(L.out_channels, [&](int64_t o0, int64_t o1, int) {
    winograd_transform_weights(g, L.W.data(), c->W_wino.data(), int(o0), int(o1));
  });
  ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int) {
    winograd_input_transform(g, n, x.data(), V, int(n0), int(n1));
  });
  ctx.pool->parallel_for(winograd_product_items(g, threads), [&](int64_t i0, int64_t i1, int) {
    winograd_forward_products(g, n, V, c->W_wino.data(), M.data(), threads, int(i0), int(i1));
  });
  ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int) {
    winograd_output_transform(g, n, M.data(), y->data(), int(n0), int(n1));
  });
  const Shape& ys = y->shape();
  add_bias(ctx, L, n, int64_t(ys[2]) * ys[3], y->data());
}

// The input tiles V are the forward's (1.56x the padded input for F(3x3, 3x3)), kept rather than
// transposed and transformed again. The products
// see the whole batch, so dU is one array: no per-thread parts to hold and sum.
void backward_winograd(ExecContext& ctx, Conv2dT<float>& L, const Tensor& x, const Tensor& dy,
                       const Conv2dT<float>::Cache& c, Tensor* dx) {
  TT_CHECK(c.W_wino_tile == 2 || c.W_wino_tile == 3, "conv backward on the Winograd path without its forward");
  const WinogradGeometry g = winograd_geometry(L, x.shape(), c.W_wino_tile);  // the forward's tile
  const int n = x.dim(0), threads = ctx.pool->num_threads();
  TT_CHECK(int64_t(c.V_wino.size()) >= winograd_v_size(g, n), "conv backward: the Winograd forward's tiles are missing");
  Tensor& dV = ctx.shared_scratch(0);
  Tensor& dM = ctx.shared_scratch(1);
  Tensor& dU = ctx.shared_scratch(2);
  if (dx) dV.resize({int(winograd_v_size(g, n))});
  dM.resize({int(winograd_m_size(g, n))});
  dU.resize({int(g.weights_size())});
  ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int) {
    winograd_output_adjoint(g, n, dy.data(), dM.data(), int(n0), int(n1));
  });
  ctx.pool->parallel_for(winograd_product_items(g, threads), [&](int64_t i0, int64_t i1, int) {
    winograd_backward_products(g, n, c.V_wino.data(), dM.data(), c.W_wino.data(), dU.data(),
                               dx ? dV.data() : nullptr, threads, int(i0), int(i1));
  });
  if (dx) {
    dx->resize(x.shape());
    ctx.pool->parallel_for(n, [&](int64_t n0, int64_t n1, int) {
      winograd_input_adjoint(g, n, dV.data(), dx->data(), int(n0), int(n1));
    });
  }
  ctx.pool->parallel_for(L.out_channels, [&](int64_t o0, int64_t o1, int) {
    winograd_weight_grad(g, dU.data(), L.dW.data(), int(o0), int(o1));
  });
  add_bias_grad(ctx, L, n, int64_t(dy.dim(2)) * dy.dim(3), dy.data());
}

}  // namespace

template <typename T>
void Conv2dT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
  y->resize(output_shape(x.shape()));
  c->x = &x;
  c->W_wino_tile = 0;  // set again below if this forward takes the Winograd path
  if constexpr (std::is_same_v<T, float>) {
    if (ctx.fast) {
      if (use_our_winograd(ctx, *this)) return forward_winograd(ctx, *this, x, y, c);
      const ConvPrimitiveShape s = primitive_shape(*this, x.shape(), y->shape(), ctx);
      if (conv_primitive_usable(s, ctx.pool->num_threads())) return forward_primitive(ctx, *this, s, x, y, c);
      if (use_direct(*this)) return forward_direct(ctx, *this, x, y);
      return forward_fast(ctx, *this, x, y, c);
    }
  }
  forward_reference(*this, x, y);
}

template <typename T>
void Conv2dT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) {
  TT_CHECK(c.x && dy.shape() == output_shape(c.x->shape()), "conv backward: dy ", dy.shape(),
           " does not match the forward output");
  ensure_grad(W, &dW);
  if (has_bias) ensure_grad(b, &db);
  if constexpr (std::is_same_v<T, float>) {
    if (ctx.fast) {
      if (use_our_winograd(ctx, *this)) return backward_winograd(ctx, *this, *c.x, dy, c, dx);
      const ConvPrimitiveShape s = primitive_shape(*this, c.x->shape(), dy.shape(), ctx);
      if (conv_primitive_usable(s, ctx.pool->num_threads()) && backward_on_primitives(ctx, s))
        return backward_primitive(ctx, *this, s, *c.x, dy, c, dx);
      if (use_direct(*this)) return backward_direct(ctx, *this, *c.x, dy, dx);
      return backward_fast(ctx, *this, *c.x, dy, c, dx);
    }
  }
  backward_reference(*this, *c.x, dy, dx);
}

bool conv2d_uses_our_winograd(const ExecContext& ctx, const Conv2d& L) { return ctx.fast && use_our_winograd(ctx, L); }

template struct Conv2dT<float>;
template struct Conv2dT<double>;

}  // namespace transteleop
