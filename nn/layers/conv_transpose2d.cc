#include "nn/layers/conv_transpose2d.h"

#include <type_traits>

#include "nn/kernels/bf16_weights.h"
#include "nn/kernels/conv_primitive.h"
#include "nn/kernels/gemm.h"
#include "nn/kernels/im2col.h"
#include "nn/kernels/image_group.h"
#include "nn/layers/conv_primitive_layer.h"
#include "nn/layers/weight_grad_reduce.h"

namespace transteleop {

template <typename T>
ConvTranspose2dT<T>::ConvTranspose2dT(int cin, int cout, int k, int s, int p, int op, bool bias)
    : in_channels(cin),
      out_channels(cout),
      kernel(k),
      stride(s),
      padding(p),
      output_padding(op),
      has_bias(bias) {
  TT_CHECK(cin > 0 && cout > 0 && k > 0 && s > 0 && p >= 0 && op >= 0 && op < s,
           "bad transposed conv config (output_padding must be < stride)");
  W.resize_zero({cin, cout, k, k});
  if (bias) b.resize_zero({cout});
}

template <typename T>
Shape ConvTranspose2dT<T>::output_shape(const Shape& x) const {
  TT_CHECK(x.rank == 4 && x[1] == in_channels, "deconv input ", x, " expected (N, ",
           in_channels, ", H, W)");
  const int oh = (x[2] - 1) * stride - 2 * padding + kernel + output_padding;
  const int ow = (x[3] - 1) * stride - 2 * padding + kernel + output_padding;
  TT_CHECK(oh > 0 && ow > 0, "deconv output would be empty for input ", x);
  return {x[0], out_channels, oh, ow};
}

template <typename T>
std::vector<ParamRefT<T>> ConvTranspose2dT<T>::params() {
  std::vector<ParamRefT<T>> p{{"weight", &W, &dW}};
  if (has_bias) p.push_back({"bias", &b, &db});
  return p;
}

namespace {

// The convolution whose adjoint this layer is: it maps y (Cout, OH, OW) to x (Cin, H, W).
template <typename T>
ConvGeometry adjoint_geometry(const ConvTranspose2dT<T>& L, const Shape& xs, const Shape& ys) {
  return {ys[1], ys[2], ys[3], L.kernel, L.stride, L.padding, xs[2], xs[3]};
}

template <typename T>
void forward_reference(const ConvTranspose2dT<T>& L, const TensorT<T>& x, TensorT<T>* y) {
  const Shape xs = x.shape(), ys = y->shape();
  const int k = L.kernel;
  for (int n = 0; n < ys[0]; ++n)
    for (int o = 0; o < ys[1]; ++o) {
      T* yo = y->data() + (int64_t(n) * ys[1] + o) * ys[2] * ys[3];
      for (int64_t q = 0; q < int64_t(ys[2]) * ys[3]; ++q) yo[q] = L.has_bias ? L.b[o] : T(0);
    }
  for (int n = 0; n < xs[0]; ++n)
    for (int c = 0; c < xs[1]; ++c)
      for (int ih = 0; ih < xs[2]; ++ih)
        for (int iw = 0; iw < xs[3]; ++iw) {
          const T v = x[((int64_t(n) * xs[1] + c) * xs[2] + ih) * xs[3] + iw];
          for (int o = 0; o < ys[1]; ++o)
            for (int i = 0; i < k; ++i) {
              const int h = ih * L.stride - L.padding + i;
              if (h < 0 || h >= ys[2]) continue;
              for (int j = 0; j < k; ++j) {
                const int w = iw * L.stride - L.padding + j;
                if (w < 0 || w >= ys[3]) continue;
                (*y)[((int64_t(n) * ys[1] + o) * ys[2] + h) * ys[3] + w] +=
                    v * L.W[((int64_t(c) * ys[1] + o) * k + i) * k + j];
              }
            }
        }
}

template <typename T>
void backward_reference(ConvTranspose2dT<T>& L, const TensorT<T>& x, const TensorT<T>& dy,
                        TensorT<T>* dx) {
  const Shape xs = x.shape(), ys = dy.shape();
  const int k = L.kernel;
  if (dx) dx->resize_zero(xs);
  if (L.has_bias)
    for (int n = 0; n < ys[0]; ++n)
      for (int o = 0; o < ys[1]; ++o)
        for (int64_t q = 0; q < int64_t(ys[2]) * ys[3]; ++q)
          L.db[o] += dy[(int64_t(n) * ys[1] + o) * ys[2] * ys[3] + q];
  for (int n = 0; n < xs[0]; ++n)
    for (int c = 0; c < xs[1]; ++c)
      for (int ih = 0; ih < xs[2]; ++ih)
        for (int iw = 0; iw < xs[3]; ++iw) {
          const int64_t xi = ((int64_t(n) * xs[1] + c) * xs[2] + ih) * xs[3] + iw;
          T gx = 0;
          for (int o = 0; o < ys[1]; ++o)
            for (int i = 0; i < k; ++i) {
              const int h = ih * L.stride - L.padding + i;
              if (h < 0 || h >= ys[2]) continue;
              for (int j = 0; j < k; ++j) {
                const int w = iw * L.stride - L.padding + j;
                if (w < 0 || w >= ys[3]) continue;
                const T g = dy[((int64_t(n) * ys[1] + o) * ys[2] + h) * ys[3] + w];
                const int64_t wi = ((int64_t(c) * ys[1] + o) * k + i) * k + j;
                gx += g * L.W[wi];
                L.dW[wi] += g * x[xi];
              }
            }
          if (dx) (*dx)[xi] = gx;
        }
}

ConvPrimitiveShape primitive_shape(const ConvTranspose2dT<float>& L, const Shape& xs, const Shape& ys,
                                   bool bf16) {
  ConvPrimitiveShape s;
  s.transposed = true, s.bf16 = bf16;
  s.n = xs[0], s.in_channels = xs[1], s.in_h = xs[2], s.in_w = xs[3];
  s.out_channels = ys[1], s.out_h = ys[2], s.out_w = ys[3];
  s.kernel = L.kernel, s.stride = L.stride, s.pad = L.padding;
  return s;
}


// col (Cout*k*k, cols) = W^T x, then col2im into y; images grouped as in Conv2d.
void forward_fast(ExecContext& ctx, const ConvTranspose2dT<float>& L, const Tensor& x, Tensor* y,
                  ConvTranspose2dT<float>::Cache* c) {
  if (ctx.bf16) refresh_bf16_copy(ctx, L.W, &c->W_bf16);
  const Bf16Operands w16{ctx.bf16 ? c->W_bf16.data() : nullptr, nullptr};
  const Shape xs = x.shape(), ys = y->shape();
  const ConvGeometry geo = adjoint_geometry(L, xs, ys);
  const int64_t R = geo.rows(), hw = geo.cols(), y_img = int64_t(ys[1]) * ys[2] * ys[3];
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
      gemm(true, ctx.bf16, a, L.W.data(), xp, col.data(), w16);
      for (int k = 0; k < g; ++k) {
        float* yn = y->data() + (n + k) * y_img;
        std::fill(yn, yn + y_img, 0.f);  // zeroed by the thread that owns the image
        col2im_add(geo, col.data() + k * hw, cols, yn);
        if (L.has_bias)
          for (int o = 0; o < ys[1]; ++o)
            for (int64_t q = 0; q < int64_t(ys[2]) * ys[3]; ++q) yn[o * ys[2] * ys[3] + q] += L.b[o];
      }
    }
  });
}

void backward_fast(ExecContext& ctx, ConvTranspose2dT<float>& L, const Tensor& x, const Tensor& dy,
                   const ConvTranspose2dT<float>::Cache& c, Tensor* dx) {
  const Bf16Operands w16{ctx.bf16 ? c.W_bf16.data() : nullptr, nullptr};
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
        if (db_t)
          for (int o = 0; o < Cout; ++o)
            for (int64_t q = 0; q < ohw; ++q) db_t[o] += dyn[o * ohw + q];
      }
      gather_images(x.data(), int(n), g, Cin, hw, buf.data());
      // dW (Cin, R) += x (Cin, cols) * col^T (cols, R)
      GemmArgs a;
      a.trans_b = true, a.m = Cin, a.n = R, a.k = cols, a.lda = cols, a.ldb = cols, a.ldc = R;
      a.beta = reduce.beta_for(t);
      gemm(true, ctx.bf16, a, buf.data(), col.data(), dW_t);
      if (dx) {
        // dx (Cin, cols) = W (Cin, R) * col (R, cols)
        GemmArgs d;
        d.m = Cin, d.n = cols, d.k = R, d.lda = R, d.ldb = cols, d.ldc = cols;
        gemm(true, ctx.bf16, d, L.W.data(), col.data(), buf.data(), w16);
        scatter_images(buf.data(), int(n), g, Cin, hw, dx->data());
      }
    }
  });
  reduce.add_into(&L.dW, L.has_bias ? &L.db : nullptr);
}

}  // namespace

template <typename T>
void ConvTranspose2dT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y,
                                  Cache* c) const {
  y->resize(output_shape(x.shape()));
  c->x = &x;
  if constexpr (std::is_same_v<T, float>) {
    if (ctx.fast) {
      const ConvPrimitiveShape s = primitive_shape(*this, x.shape(), y->shape(), ctx.bf16);
      if (conv_primitive_usable(s, ctx.pool->num_threads())) return forward_primitive(ctx, *this, s, x, y, c);
      return forward_fast(ctx, *this, x, y, c);
    }
  }
  forward_reference(*this, x, y);
}

template <typename T>
void ConvTranspose2dT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c,
                                   TensorT<T>* dx) {
  TT_CHECK(c.x && dy.shape() == output_shape(c.x->shape()), "deconv backward: dy ", dy.shape(),
           " does not match the forward output");
  ensure_grad(W, &dW);
  if (has_bias) ensure_grad(b, &db);
  if constexpr (std::is_same_v<T, float>) {
    if (ctx.fast) {
      const ConvPrimitiveShape s = primitive_shape(*this, c.x->shape(), dy.shape(), ctx.bf16);
      if (conv_primitive_usable(s, ctx.pool->num_threads()) && backward_on_primitives(ctx, s))
        return backward_primitive(ctx, *this, s, *c.x, dy, c, dx);
      return backward_fast(ctx, *this, *c.x, dy, c, dx);
    }
  }
  backward_reference(*this, *c.x, dy, dx);
}

template struct ConvTranspose2dT<float>;
template struct ConvTranspose2dT<double>;

}  // namespace transteleop
