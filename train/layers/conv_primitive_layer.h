// The oneDNN direct-primitive path shared by Conv2d and ConvTranspose2d (conv_primitive.h holds
// the primitives; the layer's shape decides which kind they are): each thread runs its chunk of
// images, the bias is added per output channel, and the weight (and bias) gradients are reduced
// over the threads in thread order (weight_grad_reduce.h), so results are deterministic.
// Layer: Conv2dT<float> or ConvTranspose2dT<float> (W, b, dW, db, has_bias, out_channels and a
// Cache with W_prim, the weights in the primitive's layout).
#pragma once

#include "train/exec_context.h"
#include "train/kernels/conv_primitive.h"
#include "train/layers/weight_grad_reduce.h"
#include "train/tensor.h"

namespace transteleop {

template <typename Layer>
void forward_primitive(ExecContext& ctx, const Layer& L, ConvPrimitiveShape s, const Tensor& x, Tensor* y,
                       typename Layer::Cache* c) {
  const Shape xs = x.shape(), ys = y->shape();
  const int64_t x_img = int64_t(xs[1]) * xs[2] * xs[3], hw = int64_t(ys[2]) * ys[3], y_img = ys[1] * hw;
  conv_primitive_prepare_weights(s, ctx.pool->num_threads(), L.W.data(), &c->W_prim);
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int) {
    ConvPrimitiveShape sc = s;
    sc.n = int(n1 - n0);
    conv_primitive_forward(sc, x.data() + n0 * x_img, c->W_prim, y->data() + n0 * y_img);
    if (L.has_bias)
      for (int64_t n = n0; n < n1; ++n)
        for (int o = 0; o < L.out_channels; ++o) {
          float* row = y->data() + n * y_img + o * hw;
          for (int64_t p = 0; p < hw; ++p) row[p] += L.b[o];
        }
  });
}

template <typename Layer>
void backward_primitive(ExecContext& ctx, Layer& L, ConvPrimitiveShape s, const Tensor& x, const Tensor& dy,
                        const typename Layer::Cache& c, Tensor* dx) {
  const Shape xs = x.shape(), ys = dy.shape();
  const int64_t x_img = int64_t(xs[1]) * xs[2] * xs[3], hw = int64_t(ys[2]) * ys[3], y_img = ys[1] * hw;
  if (dx) dx->resize(xs);
  WeightGradReduce reduce(ctx, L.W.size(), L.has_bias ? L.out_channels : 0);
  ctx.pool->parallel_for(xs[0], [&](int64_t n0, int64_t n1, int t) {
    ConvPrimitiveShape sc = s;
    sc.n = int(n1 - n0);
    const float* dyc = dy.data() + n0 * y_img;
    reduce.beta_for(t);  // the part is overwritten (written once per thread)
    conv_primitive_backward(sc, x.data() + n0 * x_img, dyc, c.W_prim, reduce.weight_part(t),
                            dx ? dx->data() + n0 * x_img : nullptr);
    if (float* db_t = reduce.bias_part(t))
      for (int64_t n = 0; n < n1 - n0; ++n)
        for (int o = 0; o < L.out_channels; ++o)
          for (int64_t p = 0; p < hw; ++p) db_t[o] += dyc[n * y_img + o * hw + p];
  });
  reduce.add_into(&L.dW, L.has_bias ? &L.db : nullptr);
}

}  // namespace transteleop
