// The PatchGAN discriminator (pix2pix's NLayerDiscriminator; docs/paper_facts.md §1, the release's
// ndf = C = 32, n_layers = L = 2), on a (N, Cin, 96, 96) image, Cin = 1 (the robot image, the
// release) or 2 (human and robot stacked, conditional pix2pix). Sizes for L = 2:
//   Conv4 s2 p1 Cin -> C, LeakyReLU(0.2)                                     96 -> 48
//   for k = 1..L-1: Conv4 s2 p1 -> min(2^k, 8) C, BN, LeakyReLU(0.2)          48 -> 24
//   Conv4 s1 p1 -> min(2^L, 8) C, BN, LeakyReLU(0.2)                          24 -> 23
//   Conv4 s1 p1 -> 1: one logit per patch (receptive field 34 px for L = 2)   23 -> 22
// Convs before a BN have no bias (pix2pix's BatchNorm default), the first and the last have one.
// forward() returns the (N, 1, 22, 22) logit map; backward() takes its gradient and returns the
// input gradient (the generator's adversarial gradient flows through it).
#pragma once

#include <memory>
#include <vector>

#include "nn/exec_context.h"
#include "nn/net/blocks.h"
#include "nn/param.h"

namespace transteleop {

// The PatchGAN discriminator (docs/paper_facts.md §1, the release's ndf 32, 2 layers).
struct PatchDiscriminatorConfig {
  int channels = 32;         // ndf: the first conv's width, doubled per layer (max 8x)
  int layers = 2;            // pix2pix's n_layers: L - 1 strided BN layers, then a stride-1 one
  bool conditional = false;  // true: D sees (human, robot) stacked (pix2pix); the release: robot only
};

template <typename T>
class PatchDiscriminatorT {
 public:
  PatchDiscriminatorT(const PatchDiscriminatorConfig& config, int in_channels);
  const TensorT<T>& forward(ExecContext& ctx, const TensorT<T>& x);
  // Writes dx when not null; adds into the parameter gradients.
  void backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();   // layer0.conv.weight, ..., layerK.bn.bias
  std::vector<ParamRefT<T>> buffers();

 private:
  std::vector<std::unique_ptr<ConvBlockT<T>>> layers_;
  TensorT<T> g_a_, g_b_;
};

using PatchDiscriminator = PatchDiscriminatorT<float>;

}  // namespace transteleop
