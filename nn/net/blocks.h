// The network's building blocks, each a fixed chain of layers with its own activations kept for
// the backward (a block object is one network instance's working data as well as its weights):
//   ConvBlock      [ReflectionPad p] -> Conv2d -> [BatchNorm2d] -> activation
//   DeconvBlock    ConvTranspose2d -> [BatchNorm2d] -> activation
//   LinearBlock    Linear -> [BatchNorm1d] -> activation
//   ResidualBlock  x + (Pad1 Conv3 BN ReLU Dropout Pad1 Conv3 BN)(x), no activation after the add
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

enum class Activation { kNone, kReLU, kLeakyReLU, kTanh };

// Applies the activation in place on y.
void activation_forward(ExecContext& ctx, Activation a, Tensor* y);
// The gradient before the activation, given y = act(x) and dy: written into *g and returned, or,
// for kNone, dy itself is returned (no copy). g may alias dy.
const Tensor& activation_backward(ExecContext& ctx, Activation a, const Tensor& y, const Tensor& dy,
                                  Tensor* g);

struct ConvBlock {
  ConvBlock(int reflect_pad, int cin, int cout, int kernel, int stride, int pad, bool conv_bias,
            bool batch_norm, Activation act);
  const Tensor& forward(ExecContext& ctx, const Tensor& x);
  void backward(ExecContext& ctx, const Tensor& dy, Tensor* dx);  // dx may be null
  std::vector<ParamRef> params();
  std::vector<ParamRef> buffers();

  ReflectionPad2d pad;
  Conv2d conv;
  bool has_bn;
  BatchNorm bn;
  Activation act;

 private:
  Tensor padded_, out_, grad_, dpadded_;  // (N, C, H, W) working tensors
  ReflectionPad2d::Cache pad_cache_;
  Conv2d::Cache conv_cache_;
  BatchNorm::Cache bn_cache_;
};

struct DeconvBlock {
  DeconvBlock(int cin, int cout, int kernel, int stride, int pad, int output_pad, bool bias,
              bool batch_norm, Activation act);
  const Tensor& forward(ExecContext& ctx, const Tensor& x);
  void backward(ExecContext& ctx, const Tensor& dy, Tensor* dx);
  std::vector<ParamRef> params();
  std::vector<ParamRef> buffers();

  ConvTranspose2d deconv;
  bool has_bn;
  BatchNorm bn;
  Activation act;

 private:
  Tensor out_, grad_;
  ConvTranspose2d::Cache deconv_cache_;
  BatchNorm::Cache bn_cache_;
};

struct LinearBlock {
  LinearBlock(int in, int out, bool batch_norm, Activation act);
  const Tensor& forward(ExecContext& ctx, const Tensor& x);
  void backward(ExecContext& ctx, const Tensor& dy, Tensor* dx);
  std::vector<ParamRef> params();
  std::vector<ParamRef> buffers();

  Linear fc;
  bool has_bn;
  BatchNorm bn;
  Activation act;

 private:
  Tensor out_, grad_;
  Linear::Cache fc_cache_;
  BatchNorm::Cache bn_cache_;
};

struct ResidualBlock {
  ResidualBlock(int channels, double dropout_p);
  const Tensor& forward(ExecContext& ctx, const Tensor& x, Rng* rng);
  void backward(ExecContext& ctx, const Tensor& dy, Tensor* dx);
  std::vector<ParamRef> params();
  std::vector<ParamRef> buffers();

  ConvBlock branch1;  // pad 1, conv 3, BN, ReLU
  Dropout dropout;
  ConvBlock branch2;  // pad 1, conv 3, BN (no activation)

 private:
  Tensor dropped_, out_, grad_;
  Dropout::Cache dropout_cache_;
};

// Name-prefixed concatenation of parameter lists.
std::vector<ParamRef> with_prefix(const std::string& prefix, std::vector<ParamRef> params);

}  // namespace transteleop
