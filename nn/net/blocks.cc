#include "nn/net/blocks.h"

#include "nn/init.h"
#include "nn/layers/tensor_ops.h"

namespace transteleop {

// ---- LayerBlock ----
template <typename T, typename Layer>
LayerBlock<T, Layer>::LayerBlock(const char* layer_name, Layer layer_in, int features,
                                 bool batch_norm, Activation a)
    : layer(std::move(layer_in)),
      has_bn(batch_norm),
      bn(features),
      act(a),
      layer_name_(layer_name) {}

template <typename T, typename Layer>
const TensorT<T>& LayerBlock<T, Layer>::forward(ExecContext& ctx, const TensorT<T>& x) {
  layer.forward(ctx, x, &out_, &layer_cache_);
  const bool fused = has_bn && BatchNormT<T>::fuses(act);
  if (has_bn) bn.forward(ctx, out_, &out_, &bn_cache_, fused ? act : Activation::kNone);
  if (!fused) activation_forward(ctx, act, &out_);
  return out_;
}

// BN's backward works in place and a separate activation backward writes grad_, so dy is never
// copied.
template <typename T, typename Layer>
void LayerBlock<T, Layer>::backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx) {
  const bool fused = has_bn && BatchNormT<T>::fuses(act);
  const TensorT<T>* g = fused ? &dy : &activation_backward(ctx, act, out_, dy, &grad_);
  if (has_bn) {
    bn.backward(ctx, *g, bn_cache_, &grad_, fused ? act : Activation::kNone);
    g = &grad_;
  }
  layer.backward(ctx, *g, layer_cache_, dx);
}

template <typename T, typename Layer>
std::vector<ParamRefT<T>> LayerBlock<T, Layer>::params() {
  std::vector<ParamRefT<T>> p;
  append_params(layer_name_ + ".", layer.params(), &p);
  if (has_bn) append_params("bn.", bn.params(), &p);
  return p;
}

template <typename T, typename Layer>
std::vector<ParamRefT<T>> LayerBlock<T, Layer>::buffers() {
  std::vector<ParamRefT<T>> p;
  if (has_bn) append_params("bn.", bn.buffers(), &p);
  return p;
}

// ---- LinearBlock, DeconvBlock ----
template <typename T>
LinearBlockT<T>::LinearBlockT(const LinearBlockOptions& o)
    : LayerBlock<T, LinearT<T>>("fc", LinearT<T>(o.in, o.out, true), o.out, o.batch_norm, o.act) {}

template <typename T>
DeconvBlockT<T>::DeconvBlockT(const DeconvBlockOptions& o)
    : LayerBlock<T, ConvTranspose2dT<T>>(
          "deconv",
          ConvTranspose2dT<T>(o.in, o.out, o.kernel, o.stride, o.pad, o.output_pad, o.bias), o.out,
          o.batch_norm, o.act) {}

// ---- ConvBlock ----
template <typename T>
ConvBlockT<T>::ConvBlockT(const ConvBlockOptions& o)
    : LayerBlock<T, Conv2dT<T>>("conv", Conv2dT<T>(o.in, o.out, o.kernel, o.stride, o.pad, o.bias),
                                o.out, o.batch_norm, o.act),
      pad(o.reflect_pad) {}

template <typename T>
const TensorT<T>& ConvBlockT<T>::forward(ExecContext& ctx, const TensorT<T>& x) {
  if (pad.pad == 0) return LayerBlock<T, Conv2dT<T>>::forward(ctx, x);
  pad.forward(ctx, x, &padded_, &pad_cache_);
  return LayerBlock<T, Conv2dT<T>>::forward(ctx, padded_);
}

template <typename T>
void ConvBlockT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx) {
  if (pad.pad == 0) return LayerBlock<T, Conv2dT<T>>::backward(ctx, dy, dx);
  LayerBlock<T, Conv2dT<T>>::backward(ctx, dy, dx ? &dpadded_ : nullptr);
  if (dx) pad.backward(ctx, dpadded_, pad_cache_, dx);
}

// ---- ResidualBlock ----
template <typename T>
ResidualBlockT<T>::ResidualBlockT(const ResidualBlockOptions& o)
    : branch1({.in = o.channels,
               .out = o.channels,
               .kernel = 3,
               .reflect_pad = 1,
               .bias = false,
               .batch_norm = true,
               .act = Activation::kReLU}),
      dropout(o.dropout),
      branch2({.in = o.channels,
               .out = o.channels,
               .kernel = 3,
               .reflect_pad = 1,
               .bias = false,
               .batch_norm = true,
               .act = Activation::kNone}) {}

template <typename T>
const TensorT<T>& ResidualBlockT<T>::forward(ExecContext& ctx, const TensorT<T>& x, Rng* rng) {
  const TensorT<T>& h = branch1.forward(ctx, x);
  dropout.forward(ctx, h, &dropped_, &dropout_cache_, rng);
  const TensorT<T>& b = branch2.forward(ctx, dropped_);
  add_forward(ctx, x, b, &out_);
  return out_;
}

// d(x + f(x)) = dy + f'(x)^T dy.
template <typename T>
void ResidualBlockT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx) {
  branch2.backward(ctx, dy, &grad_);
  dropout.backward(ctx, grad_, dropout_cache_, &grad_);
  branch1.backward(ctx, grad_, dx);
  accumulate(ctx, dy, dx);
}

template <typename T>
std::vector<ParamRefT<T>> ResidualBlockT<T>::params() {
  std::vector<ParamRefT<T>> p;
  append_params("branch1.", branch1.params(), &p);
  append_params("branch2.", branch2.params(), &p);
  return p;
}

template <typename T>
std::vector<ParamRefT<T>> ResidualBlockT<T>::buffers() {
  std::vector<ParamRefT<T>> p;
  append_params("branch1.", branch1.buffers(), &p);
  append_params("branch2.", branch2.buffers(), &p);
  return p;
}

// ---- init ----
template <typename T>
void init_release_params(const std::vector<ParamRefT<T>>& params, Rng* rng) {
  for (auto& p : params) {
    if (p.name.ends_with("bias"))
      p.value->zero();
    else if (p.name.find("bn.") != std::string::npos)
      init_bn_gamma(p.value, rng);
    else
      init_weight(p.value, rng);
  }
}

#define TT_INSTANTIATE_BLOCKS(T)                      \
  template struct LayerBlock<T, LinearT<T>>;          \
  template struct LayerBlock<T, Conv2dT<T>>;          \
  template struct LayerBlock<T, ConvTranspose2dT<T>>; \
  template struct LinearBlockT<T>;                    \
  template struct DeconvBlockT<T>;                    \
  template struct ConvBlockT<T>;                      \
  template struct ResidualBlockT<T>;                  \
  template void init_release_params(const std::vector<ParamRefT<T>>&, Rng*);
TT_INSTANTIATE_BLOCKS(float)
TT_INSTANTIATE_BLOCKS(double)
#undef TT_INSTANTIATE_BLOCKS

}  // namespace transteleop
