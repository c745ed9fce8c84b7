#include "nn/layers/conv2d.h"

#include <type_traits>

#include "nn/kernels/conv2d_direct.h"
#include "nn/kernels/conv2d_reference.h"
#include "nn/kernels/conv_primitive_backend.h"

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

ConvPrimitiveShape primitive_shape(const Conv2d& L, const Shape& xs, const Shape& ys, const ExecContext& ctx) {
  ConvPrimitiveShape s;
  s.bf16 = ctx.bf16;
  s.winograd = ctx.winograd;
  s.n = xs[0], s.in_channels = xs[1], s.in_h = xs[2], s.in_w = xs[3];
  s.out_channels = ys[1], s.out_h = ys[2], s.out_w = ys[3];
  s.kernel = L.kernel, s.stride = L.stride, s.pad = L.padding;
  return s;
}

// fp32 3x3 stride-1 convs with >= 16 channels on both sides (the residual blocks) on our Winograd
// kernels when Winograd is asked for and oneDNN has none on this CPU (below AVX-512).
bool use_our_winograd(const ExecContext& ctx, const Conv2d& L) {
  return ctx.winograd && !ctx.bf16 && conv2d_winograd_supports(L.args()) && L.in_channels >= 16 &&
         L.out_channels >= 16 && !conv_winograd_available();
}

// The fast backend of a float forward of x (N, Cin, H, W) into y (sized).
ConvBackend choose_backend(ExecContext& ctx, const Conv2d& L, const Shape& xs, const Shape& ys) {
  if (use_our_winograd(ctx, L)) return ConvBackend::kWinograd;
  if (conv_primitive_usable(ctx.workspace(0).conv_primitives, primitive_shape(L, xs, ys, ctx), ctx.pool->num_threads()))
    return ConvBackend::kPrimitives;
  if (conv2d_direct_preferred(L.args())) return ConvBackend::kDirect;
  return ConvBackend::kGemm;
}

}  // namespace

template <typename T>
void Conv2dT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
  y->resize(output_shape(x.shape()));
  c->x = &x;
  c->backend = ConvBackend::kReference;
  if constexpr (std::is_same_v<T, float>) {
    if (ctx.fast) c->backend = choose_backend(ctx, *this, x.shape(), y->shape());
    switch (c->backend) {
      case ConvBackend::kWinograd:
        return conv2d_winograd_forward(ctx, args(), x, y, ctx.winograd_tile,
                                       &backend_state<ConvWinogradState>(&c->state));
      case ConvBackend::kPrimitives:
        return conv_primitive_layer_forward(ctx, args(), primitive_shape(*this, x.shape(), y->shape(), ctx), x, y,
                                            &backend_state<ConvPrimitiveWeights>(&c->state));
      case ConvBackend::kDirect:
        c->state.template emplace<std::monostate>();
        return conv2d_direct_forward(ctx, args(), x, y);
      case ConvBackend::kGemm:
        return conv2d_gemm_forward(ctx, args(), x, y, &backend_state<ConvGemmState>(&c->state));
      case ConvBackend::kReference: break;
    }
  }
  c->state.template emplace<std::monostate>();
  conv2d_reference_forward(args(), x, y);
}

template <typename T>
void Conv2dT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) {
  TT_CHECK(c.x && dy.shape() == output_shape(c.x->shape()), "conv backward: dy ", dy.shape(),
           " does not match the forward output");
  ensure_grad(W, &dW);
  if (has_bias) ensure_grad(b, &db);
  const TensorT<T>& x = *c.x;
  if constexpr (std::is_same_v<T, float>) {
    switch (c.backend) {
      case ConvBackend::kWinograd:
        return conv2d_winograd_backward(ctx, args(), x, dy, std::get<ConvWinogradState>(c.state), grads(), dx);
      case ConvBackend::kPrimitives: {
        const ConvPrimitiveShape s = primitive_shape(*this, x.shape(), dy.shape(), ctx);
        if (backward_on_primitives(ctx, s))
          return conv_primitive_layer_backward(ctx, args(), s, x, dy, std::get<ConvPrimitiveWeights>(c.state),
                                               grads(), dx);
        return conv2d_gemm_backward(ctx, args(), x, dy, nullptr, grads(), dx);
      }
      case ConvBackend::kDirect: return conv2d_direct_backward(ctx, args(), x, dy, grads(), dx);
      case ConvBackend::kGemm:
        return conv2d_gemm_backward(ctx, args(), x, dy, &std::get<ConvGemmState>(c.state), grads(), dx);
      case ConvBackend::kReference: break;
    }
  }
  conv2d_reference_backward(args(), x, dy, grads(), dx);
}

bool conv2d_uses_our_winograd(const ExecContext& ctx, const Conv2d& L) { return ctx.fast && use_our_winograd(ctx, L); }

template struct Conv2dT<float>;
template struct Conv2dT<double>;

}  // namespace transteleop
