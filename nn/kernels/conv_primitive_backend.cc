#include "nn/kernels/conv_primitive_backend.h"

#include "nn/kernels/weight_grad_reduce.h"

namespace transteleop {

bool whole_batch_call(ExecContext& ctx, const ConvPrimitiveShape& s, ConvPrimitiveShape* w) {
  const int threads = ctx.pool->num_threads();
  if (threads <= 1 || !s.winograd || s.n < 2 * threads) return false;
  *w = s;
  w->omp_threads = threads;
  return conv_primitive_is_winograd(ctx.workspace(0).conv_primitives, *w);
}

bool backward_on_primitives(const ExecContext& ctx, const ConvPrimitiveShape& s) {
  switch (ctx.conv_backward) {
    case ExecContext::ConvBackward::kPrimitives: return true;
    case ExecContext::ConvBackward::kGemm: return false;
    case ExecContext::ConvBackward::kAuto: break;
  }
  return conv_primitive_backward_preferred(s);
}

void add_bias(ExecContext& ctx, const ConvParams& L, int64_t n, int64_t hw, float* y) {
  if (!L.has_bias) return;
  ctx.pool->parallel_for(n * L.out_channels, [&](int64_t b, int64_t e, int) {
    for (int64_t r = b; r < e; ++r) {
      const float bias = L.b[int(r % L.out_channels)];
      float* row = y + r * hw;
      for (int64_t p = 0; p < hw; ++p) row[p] += bias;
    }
  });
}

void add_bias_grad(ExecContext& ctx, const ConvParams& L, int64_t n, int64_t hw, const float* dy, Tensor* db) {
  if (!L.has_bias) return;
  ctx.pool->parallel_for(L.out_channels, [&](int64_t o0, int64_t o1, int) {
    for (int64_t o = o0; o < o1; ++o) {
      float sum = 0.f;
      for (int64_t img = 0; img < n; ++img) {
        const float* row = dy + (img * L.out_channels + o) * hw;
        for (int64_t p = 0; p < hw; ++p) sum += row[p];
      }
      (*db)[int(o)] += sum;
    }
  });
}

void conv_primitive_layer_forward(ExecContext& ctx, const ConvParams& L, const ConvPrimitiveShape& s,
                                  const Tensor& x, Tensor* y, ConvPrimitiveWeights* w) {
  const Shape xs = x.shape(), ys = y->shape();
  const int64_t x_img = int64_t(xs[1]) * xs[2] * xs[3], hw = int64_t(ys[2]) * ys[3], y_img = ys[1] * hw;
  if (!(ctx.frozen_weights && w->prepared))
    conv_primitive_prepare_weights(ctx.workspace(0).conv_primitives, s, ctx.pool->num_threads(), L.W.data(), w,
                                   backward_on_primitives(ctx, s));
  ConvPrimitiveShape whole;
  if (whole_batch_call(ctx, s, &whole)) {
    conv_primitive_forward(ctx.workspace(0).conv_primitives, whole, x.data(), *w, y->data());
    return add_bias(ctx, L, xs[0], hw, y->data());
  }
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int t) {
    ConvPrimitiveShape sc = s;
    sc.n = int(n1 - n0);
    conv_primitive_forward(ctx.workspace(t).conv_primitives, sc, x.data() + n0 * x_img, *w, y->data() + n0 * y_img);
    if (L.has_bias)
      for (int64_t n = n0; n < n1; ++n)
        for (int o = 0; o < L.out_channels; ++o) {
          float* row = y->data() + n * y_img + o * hw;
          for (int64_t p = 0; p < hw; ++p) row[p] += L.b[o];
        }
  });
}

void conv_primitive_layer_backward(ExecContext& ctx, const ConvParams& L, const ConvPrimitiveShape& s,
                                   const Tensor& x, const Tensor& dy, const ConvPrimitiveWeights& w, ConvGrads G,
                                   Tensor* dx) {
  const Shape xs = x.shape(), ys = dy.shape();
  const int64_t x_img = int64_t(xs[1]) * xs[2] * xs[3], hw = int64_t(ys[2]) * ys[3], y_img = ys[1] * hw;
  if (dx) dx->resize(xs);
  WeightGradReduce reduce(ctx, L.W.size(), L.has_bias ? L.out_channels : 0);
  ConvPrimitiveShape whole;
  if (whole_batch_call(ctx, s, &whole)) {
    reduce.beta_for(0);  // part 0 holds the whole gradient
    conv_primitive_backward(ctx.workspace(0).conv_primitives, whole, x.data(), dy.data(), w, reduce.weight_part(0),
                            dx ? dx->data() : nullptr);
    if (float* db = reduce.bias_part(0))
      for (int64_t n = 0; n < xs[0]; ++n)
        for (int o = 0; o < L.out_channels; ++o)
          for (int64_t p = 0; p < hw; ++p) db[o] += dy[n * y_img + o * hw + p];
    return reduce.add_into(&G.dW, L.has_bias ? &G.db : nullptr);
  }
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int t) {
    ConvPrimitiveShape sc = s;
    sc.n = int(n1 - n0);
    const float* dyc = dy.data() + n0 * y_img;
    reduce.beta_for(t);  // the part is overwritten (written once per thread)
    conv_primitive_backward(ctx.workspace(t).conv_primitives, sc, x.data() + n0 * x_img, dyc, w, reduce.weight_part(t),
                            dx ? dx->data() + n0 * x_img : nullptr);
    if (float* db_t = reduce.bias_part(t))
      for (int64_t n = 0; n < n1 - n0; ++n)
        for (int o = 0; o < L.out_channels; ++o)
          for (int64_t p = 0; p < hw; ++p) db_t[o] += dyc[n * y_img + o * hw + p];
  });
  reduce.add_into(&G.dW, L.has_bias ? &G.db : nullptr);
}

}  // namespace transteleop
