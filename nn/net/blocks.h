// The networks' building blocks, each a fixed chain of layers keeping its own activations for the
// backward (a block object is one network instance's working data as well as its weights):
//   LinearBlock    Linear -> [BatchNorm1d] -> act           x (N, in) -> y (N, out)
//   ConvBlock      [ReflectionPad p] -> Conv2d -> [BatchNorm2d] -> act
//                                                           x (N, in, H, W) -> y (N, out, OH, OW)
//   DeconvBlock    ConvTranspose2d -> [BatchNorm2d] -> act
//   ResidualBlock  x + (Pad1 Conv3 BN ReLU Dropout Pad1 Conv3 BN)(x), no activation after the add
// Templated on the scalar so whole networks can be gradient-checked in double. BN runs in place on
// the layer's output, with a piecewise-linear activation fused into its passes (BatchNorm::fuses);
// any other activation runs after it. Blocks are built from named options:
//   ConvBlock({.in = 1, .out = 32, .kernel = 7, .reflect_pad = 3, .bias = false,
//              .batch_norm = true, .act = Activation::kLeakyReLU})
// Parameter names follow the PyTorch reference modules (conv.weight, bn.running_mean, ...).
#pragma once

#include <string>
#include <vector>

#include "core/rng.h"
#include "nn/exec_context.h"
#include "nn/layers/activations.h"
#include "nn/layers/batch_norm.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/conv_transpose2d.h"
#include "nn/layers/dropout.h"
#include "nn/layers/linear.h"
#include "nn/layers/reflection_pad2d.h"
#include "nn/param.h"

namespace transteleop {

struct LinearBlockOptions {
  int in = 0, out = 0;  // features
  bool batch_norm = false;
  Activation act = Activation::kNone;
};

struct ConvBlockOptions {
  int in = 0, out = 0;  // channels
  int kernel = 3;
  int stride = 1;
  int pad = 0;          // the conv's zero padding
  int reflect_pad = 0;  // reflection padding before the conv
  bool bias = true;
  bool batch_norm = false;
  Activation act = Activation::kNone;
};

struct DeconvBlockOptions {
  int in = 0, out = 0;  // channels
  int kernel = 3;
  int stride = 1;
  int pad = 0;
  int output_pad = 0;
  bool bias = true;
  bool batch_norm = false;
  Activation act = Activation::kNone;
};

struct ResidualBlockOptions {
  int channels = 0;
  double dropout = 0;  // the probability of zeroing a value between the two convs
};

// Layer -> [BatchNorm] -> act, the chain of every block; Layer is LinearT, Conv2dT or
// ConvTranspose2dT of T, its parameters named layer_name.weight, layer_name.bias.
template <typename T, typename Layer>
struct LayerBlock {
  LayerBlock(const char* layer_name, Layer layer, int features, bool batch_norm, Activation act);
  const TensorT<T>& forward(ExecContext& ctx, const TensorT<T>& x);
  // Writes dx (skipped when null), adds into the parameter gradients.
  void backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();   // <layer_name>.weight, [.bias], [bn.weight, bn.bias]
  std::vector<ParamRefT<T>> buffers();  // [bn.running_mean, bn.running_var]
  const TensorT<T>& output() const { return out_; }  // the last forward's y

  Layer layer;
  bool has_bn;
  BatchNormT<T> bn;
  Activation act;

 private:
  std::string layer_name_;
  TensorT<T> out_, grad_;  // y, and the gradient at the layer's output (same shape)
  typename Layer::Cache layer_cache_;
  typename BatchNormT<T>::Cache bn_cache_;
};

template <typename T>
struct LinearBlockT : LayerBlock<T, LinearT<T>> {
  explicit LinearBlockT(const LinearBlockOptions& o);
};

template <typename T>
struct DeconvBlockT : LayerBlock<T, ConvTranspose2dT<T>> {
  explicit DeconvBlockT(const DeconvBlockOptions& o);
};

template <typename T>
struct ConvBlockT : LayerBlock<T, Conv2dT<T>> {
  explicit ConvBlockT(const ConvBlockOptions& o);
  // The chain with the reflection padding in front.
  const TensorT<T>& forward(ExecContext& ctx, const TensorT<T>& x);
  void backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx);  // dx may be null

  ReflectionPad2dT<T> pad;

 private:
  TensorT<T> padded_, dpadded_;  // (N, in, H + 2p, W + 2p)
  typename ReflectionPad2dT<T>::Cache pad_cache_;
};

template <typename T>
struct ResidualBlockT {
  explicit ResidualBlockT(const ResidualBlockOptions& o);
  const TensorT<T>& forward(ExecContext& ctx, const TensorT<T>& x, Rng* rng);
  void backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();  // branch1.conv.weight, ..., branch2.bn.bias
  std::vector<ParamRefT<T>> buffers();

  ConvBlockT<T> branch1;  // pad 1, conv 3, BN, ReLU
  DropoutT<T> dropout;
  ConvBlockT<T> branch2;  // pad 1, conv 3, BN (no activation)

 private:
  TensorT<T> dropped_, out_, grad_;  // (N, C, H, W)
  typename DropoutT<T>::Cache dropout_cache_;
};

using LinearBlock = LinearBlockT<float>;
using ConvBlock = ConvBlockT<float>;
using DeconvBlock = DeconvBlockT<float>;
using ResidualBlock = ResidualBlockT<float>;

// docs/paper_facts.md §1 init by parameter name: BN weights N(1, 0.02), biases 0, other weights
// N(0, 0.02), drawn in the order of params.
template <typename T>
void init_release_params(const std::vector<ParamRefT<T>>& params, Rng* rng);

}  // namespace transteleop
