#include "nn/layers/conv_transpose2d.h"

#include <type_traits>

#include "nn/kernels/conv_primitive_backend.h"
#include "nn/kernels/conv_transpose2d_gemm.h"
#include "nn/kernels/conv_transpose2d_reference.h"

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

ConvPrimitiveShape primitive_shape(const ConvTranspose2d& L, const Shape& xs, const Shape& ys, bool bf16) {
  ConvPrimitiveShape s;
  s.transposed = true, s.bf16 = bf16;
  s.n = xs[0], s.in_channels = xs[1], s.in_h = xs[2], s.in_w = xs[3];
  s.out_channels = ys[1], s.out_h = ys[2], s.out_w = ys[3];
  s.kernel = L.kernel, s.stride = L.stride, s.pad = L.padding;
  return s;
}

}  // namespace

template <typename T>
void ConvTranspose2dT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y,
                                  Cache* c) const {
  y->resize(output_shape(x.shape()));
  c->x = &x;
  c->backend = ConvBackend::kReference;
  if constexpr (std::is_same_v<T, float>) {
    if (ctx.fast) {
      const ConvPrimitiveShape s = primitive_shape(*this, x.shape(), y->shape(), ctx.bf16);
      if (conv_primitive_usable(ctx.workspace(0).conv_primitives, s, ctx.pool->num_threads())) {
        c->backend = ConvBackend::kPrimitives;
        return conv_primitive_layer_forward(ctx, args(), s, x, y, &backend_state<ConvPrimitiveWeights>(&c->state));
      }
      c->backend = ConvBackend::kGemm;
      return conv_transpose2d_gemm_forward(ctx, args(), x, y, &backend_state<ConvGemmState>(&c->state));
    }
  }
  c->state.template emplace<std::monostate>();
  conv_transpose2d_reference_forward(args(), x, y);
}

template <typename T>
void ConvTranspose2dT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c,
                                   TensorT<T>* dx) {
  TT_CHECK(c.x && dy.shape() == output_shape(c.x->shape()), "deconv backward: dy ", dy.shape(),
           " does not match the forward output");
  ensure_grad(W, &dW);
  if (has_bias) ensure_grad(b, &db);
  const TensorT<T>& x = *c.x;
  if constexpr (std::is_same_v<T, float>) {
    switch (c.backend) {
      case ConvBackend::kPrimitives: {
        const ConvPrimitiveShape s = primitive_shape(*this, x.shape(), dy.shape(), ctx.bf16);
        if (backward_on_primitives(ctx, s))
          return conv_primitive_layer_backward(ctx, args(), s, x, dy, std::get<ConvPrimitiveWeights>(c.state),
                                               grads(), dx);
        return conv_transpose2d_gemm_backward(ctx, args(), x, dy, nullptr, grads(), dx);
      }
      case ConvBackend::kGemm:
        return conv_transpose2d_gemm_backward(ctx, args(), x, dy, &std::get<ConvGemmState>(c.state), grads(), dx);
      default: break;
    }
  }
  conv_transpose2d_reference_backward(args(), x, dy, grads(), dx);
}

template struct ConvTranspose2dT<float>;
template struct ConvTranspose2dT<double>;

}  // namespace transteleop
