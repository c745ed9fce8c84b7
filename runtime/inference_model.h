// The frozen inference path of a Transteleop generator, as export makes it and a .ttm file
// holds it (docs/model_format.md): STN (optional) + encoder + embedding + joint module, no
// decoder, BatchNorm folded into the layer before it, dropout removed, and the joint output map
// folded into the last layer, so the network's output is the joint angles in radians.
//
// The graph is fixed by `net` (the generator's resolved widths); the layers are the list below,
// in this order and with these names, each a convolution or a fully connected layer with a bias
// and its activation:
//   stn.loc1   conv 7x7 1 -> 8, no padding      then MaxPool 2, ReLU   (with the STN)
//   stn.loc2   conv 5x5 8 -> 10                 then MaxPool 2, ReLU
//   stn.fc1    fc -> 256 ReLU, stn.fc2 fc -> 32 ReLU, stn.fc3 fc -> 6 = theta (2x3 affine), then
//              the affine grid and bilinear sampling of the input (align_corners false, zeros)
//   enc.conv0  reflection pad 3, conv 7x7 1 -> B, LeakyReLU 0.2
//   enc.conv1..4  conv 3x3 stride 2 pad 1, doubling to 16B, LeakyReLU 0.2
//   enc.res<i>.branch1  reflection pad 1, conv 3x3, ReLU;  enc.res<i>.branch2  reflection pad 1,
//              conv 3x3, no activation; the block's output is its input + branch2
//   (flatten, channel-major: the encoder's (16B, S/16, S/16) map)
//   emb.pose   fc -> P LeakyReLU 0.2,  emb.r  fc -> Z ReLU
//   joint.fc0 .. joint.fc<k-1>  fc -> joint_hidden ReLU,  joint.fc<k>  fc -> J, no activation
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nn/layers/activations.h"
#include "nn/net/transteleop_net.h"
#include "nn/tensor.h"
#include "render/hand_crop.h"

namespace transteleop {

// How the weights are stored (and so how the engine runs): fp32, or bf16 weights with fp32
// biases (the engine then feeds bf16 operands to the products, accumulating in fp32).
enum class ModelPrecision { kFp32, kBf16 };
const char* precision_name(ModelPrecision p);  // "fp32", "bf16"

struct FoldedLayer {
  enum class Kind { kConv, kLinear };
  std::string name;  // "enc.conv0", "joint.fc2", ...
  Kind kind = Kind::kConv;
  int in = 0, out = 0;                 // channels or features
  int kernel = 1, stride = 1, pad = 0;  // conv: square kernel, zero padding
  int reflect_pad = 0;                 // conv: reflection padding before it
  Activation act = Activation::kNone;  // kLeakyReLU is slope 0.2 (kLeakyReLUSlope)
  Tensor weight;  // conv (out, in, k, k), linear (out, in); bf16 models hold bf16-exact values
  Tensor bias;    // (out)
};

// What the robot side needs besides the weights.
struct ModelInfo {
  std::string model_kind;                // the trained model: "transteleop", "ganteleop"
  std::vector<std::string> joint_names;  // J, the network's output order (rh_FFJ4, ...)
  std::vector<double> lower_rad, upper_rad;  // J, the joint limits of the training labels
  // The input: crop_hand with these options on a depth frame in mm gives the network's
  // (S, S) input in [-1, 1] (near -1, background and beyond the depth cube +1).
  HandCropOptions crop;
  std::string config_digest;  // CRC-32 (8 hex digits) of the training run's config text
  std::string source;         // the checkpoint it was exported from, with its digest
};

struct InferenceModel {
  ModelInfo info;
  TransteleopConfig net;  // widths resolved; decoder false
  ModelPrecision precision = ModelPrecision::kFp32;
  std::vector<FoldedLayer> layers;  // the order above

  // The layer named `name`; Error naming it when absent.
  const FoldedLayer& layer(const std::string& name) const;
  int joints() const { return int(info.joint_names.size()); }
  int image_size() const { return net.image_size; }
};

// The layer list `net` must have (names, kinds, shapes, activations; weights empty): what
// export fills and what loading checks a file against.
std::vector<FoldedLayer> expected_layers(const TransteleopConfig& net);

}  // namespace transteleop
