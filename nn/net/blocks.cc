#include "nn/net/blocks.h"

#include "nn/layers/tensor_ops.h"

namespace transteleop {

void activation_forward(ExecContext& ctx, Activation a, Tensor* y) {
  switch (a) {
    case Activation::kNone:
      return;
    case Activation::kReLU: {
      ReLU::Cache c;
      return ReLU{}.forward(ctx, *y, y, &c);
    }
    case Activation::kLeakyReLU: {
      LeakyReLU::Cache c;
      return LeakyReLU(0.2).forward(ctx, *y, y, &c);
    }
    case Activation::kTanh: {
      Tanh::Cache c;
      return Tanh{}.forward(ctx, *y, y, &c);
    }
  }
}

namespace {
// BN and a following (leaky) ReLU run as one pass forward and one backward (BatchNorm's
// post_slope); other activations run after BN.
bool bn_fuses(Activation act) {
  return act == Activation::kNone || act == Activation::kReLU || act == Activation::kLeakyReLU;
}
float bn_slope(Activation act) {
  return act == Activation::kReLU ? 0.f : act == Activation::kLeakyReLU ? 0.2f : 1.f;
}
// BN (in place: BN keeps xhat itself) and act; true if act was fused.
bool bn_forward_fused(ExecContext& ctx, BatchNorm& bn, Activation act, Tensor* y, BatchNorm::Cache* c) {
  bn.forward(ctx, *y, y, c, bn_fuses(act) ? bn_slope(act) : 1.f);
  return bn_fuses(act);
}
// The gradient at BN's input from dy at the block's output (act after BN); in grad (may be dy's
// storage only if dy is grad). No copy of dy: a separate activation backward writes grad, and BN
// works in place.
const Tensor& bn_backward_fused(ExecContext& ctx, BatchNorm& bn, Activation act, const BatchNorm::Cache& c,
                                const Tensor& y, const Tensor& dy, Tensor* grad) {
  if (bn_fuses(act)) {
    bn.backward(ctx, dy, c, grad, bn_slope(act));
  } else {
    const Tensor& g = activation_backward(ctx, act, y, dy, grad);
    bn.backward(ctx, g, c, grad);
  }
  return *grad;
}
}  // namespace

const Tensor& activation_backward(ExecContext& ctx, Activation a, const Tensor& y, const Tensor& dy,
                                  Tensor* g) {
  switch (a) {
    case Activation::kNone:
      return dy;
    case Activation::kReLU:
      ReLU{}.backward(ctx, dy, ReLU::Cache{&y}, g);
      return *g;
    case Activation::kLeakyReLU:
      LeakyReLU(0.2).backward(ctx, dy, LeakyReLU::Cache{&y}, g);
      return *g;
    case Activation::kTanh:
      Tanh{}.backward(ctx, dy, Tanh::Cache{&y}, g);
      return *g;
  }
  return dy;
}

std::vector<ParamRef> with_prefix(const std::string& prefix, std::vector<ParamRef> params) {
  for (auto& p : params) p.name = prefix + p.name;
  return params;
}

namespace {
void append(std::vector<ParamRef>* to, const std::string& prefix, std::vector<ParamRef> from) {
  for (auto& p : with_prefix(prefix, std::move(from))) to->push_back(p);
}
}  // namespace

// ---- ConvBlock ----
ConvBlock::ConvBlock(int reflect_pad, int cin, int cout, int kernel, int stride, int p,
                     bool conv_bias, bool batch_norm, Activation a)
    : pad(reflect_pad), conv(cin, cout, kernel, stride, p, conv_bias), has_bn(batch_norm),
      bn(cout), act(a) {}

const Tensor& ConvBlock::forward(ExecContext& ctx, const Tensor& x) {
  const Tensor* in = &x;
  if (pad.pad > 0) {
    pad.forward(ctx, x, &padded_, &pad_cache_);
    in = &padded_;
  }
  conv.forward(ctx, *in, &out_, &conv_cache_);
  if (!has_bn || !bn_forward_fused(ctx, bn, act, &out_, &bn_cache_)) activation_forward(ctx, act, &out_);
  return out_;
}

void ConvBlock::backward(ExecContext& ctx, const Tensor& dy, Tensor* dx) {
  const Tensor* g = has_bn ? &bn_backward_fused(ctx, bn, act, bn_cache_, out_, dy, &grad_)
                           : &activation_backward(ctx, act, out_, dy, &grad_);
  if (pad.pad > 0) {
    conv.backward(ctx, *g, conv_cache_, dx ? &dpadded_ : nullptr);
    if (dx) pad.backward(ctx, dpadded_, pad_cache_, dx);
  } else {
    conv.backward(ctx, *g, conv_cache_, dx);
  }
}

std::vector<ParamRef> ConvBlock::params() {
  std::vector<ParamRef> p;
  append(&p, "conv.", conv.params());
  if (has_bn) append(&p, "bn.", bn.params());
  return p;
}
std::vector<ParamRef> ConvBlock::buffers() {
  return has_bn ? with_prefix("bn.", bn.buffers()) : std::vector<ParamRef>{};
}

// ---- DeconvBlock ----
DeconvBlock::DeconvBlock(int cin, int cout, int kernel, int stride, int p, int op, bool bias,
                         bool batch_norm, Activation a)
    : deconv(cin, cout, kernel, stride, p, op, bias), has_bn(batch_norm), bn(cout), act(a) {}

const Tensor& DeconvBlock::forward(ExecContext& ctx, const Tensor& x) {
  deconv.forward(ctx, x, &out_, &deconv_cache_);
  if (!has_bn || !bn_forward_fused(ctx, bn, act, &out_, &bn_cache_)) activation_forward(ctx, act, &out_);
  return out_;
}

void DeconvBlock::backward(ExecContext& ctx, const Tensor& dy, Tensor* dx) {
  const Tensor* g = has_bn ? &bn_backward_fused(ctx, bn, act, bn_cache_, out_, dy, &grad_)
                           : &activation_backward(ctx, act, out_, dy, &grad_);
  deconv.backward(ctx, *g, deconv_cache_, dx);
}

std::vector<ParamRef> DeconvBlock::params() {
  std::vector<ParamRef> p;
  append(&p, "deconv.", deconv.params());
  if (has_bn) append(&p, "bn.", bn.params());
  return p;
}
std::vector<ParamRef> DeconvBlock::buffers() {
  return has_bn ? with_prefix("bn.", bn.buffers()) : std::vector<ParamRef>{};
}

// ---- LinearBlock ----
LinearBlock::LinearBlock(int in, int out, bool batch_norm, Activation a)
    : fc(in, out, true), has_bn(batch_norm), bn(out), act(a) {}

const Tensor& LinearBlock::forward(ExecContext& ctx, const Tensor& x) {
  fc.forward(ctx, x, &out_, &fc_cache_);
  if (!has_bn || !bn_forward_fused(ctx, bn, act, &out_, &bn_cache_)) activation_forward(ctx, act, &out_);
  return out_;
}

void LinearBlock::backward(ExecContext& ctx, const Tensor& dy, Tensor* dx) {
  const Tensor* g = has_bn ? &bn_backward_fused(ctx, bn, act, bn_cache_, out_, dy, &grad_)
                           : &activation_backward(ctx, act, out_, dy, &grad_);
  fc.backward(ctx, *g, fc_cache_, dx);
}

std::vector<ParamRef> LinearBlock::params() {
  std::vector<ParamRef> p;
  append(&p, "fc.", fc.params());
  if (has_bn) append(&p, "bn.", bn.params());
  return p;
}
std::vector<ParamRef> LinearBlock::buffers() {
  return has_bn ? with_prefix("bn.", bn.buffers()) : std::vector<ParamRef>{};
}

// ---- ResidualBlock ----
ResidualBlock::ResidualBlock(int c, double dropout_p)
    : branch1(1, c, c, 3, 1, 0, false, true, Activation::kReLU),
      dropout(dropout_p),
      branch2(1, c, c, 3, 1, 0, false, true, Activation::kNone) {}

const Tensor& ResidualBlock::forward(ExecContext& ctx, const Tensor& x, Rng* rng) {
  const Tensor& h = branch1.forward(ctx, x);
  dropout.forward(ctx, h, &dropped_, &dropout_cache_, rng);
  const Tensor& b = branch2.forward(ctx, dropped_);
  add_forward(ctx, x, b, &out_);
  return out_;
}

// d(x + f(x)) = dy + f'(x)^T dy.
void ResidualBlock::backward(ExecContext& ctx, const Tensor& dy, Tensor* dx) {
  branch2.backward(ctx, dy, &grad_);
  dropout.backward(ctx, grad_, dropout_cache_, &grad_);
  branch1.backward(ctx, grad_, dx);
  accumulate(ctx, dy, dx);
}

std::vector<ParamRef> ResidualBlock::params() {
  std::vector<ParamRef> p;
  append(&p, "branch1.", branch1.params());
  append(&p, "branch2.", branch2.params());
  return p;
}
std::vector<ParamRef> ResidualBlock::buffers() {
  std::vector<ParamRef> p;
  append(&p, "branch1.", branch1.buffers());
  append(&p, "branch2.", branch2.buffers());
  return p;
}

}  // namespace transteleop
