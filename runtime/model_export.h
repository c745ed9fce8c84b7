// Export: a trained Transteleop generator's tensors -> the frozen inference path
// (runtime/inference_model.h). Each BatchNorm is folded into the layer before it with its running
// statistics (eval mode): with s = gamma / sqrt(running_var + eps),
//   W' = s W (per output channel),  b' = s (b - running_mean) + beta,
// dropout is dropped (the identity in eval mode), the decoder is left out, and the joint output
// map (nn/net/joint_output.h) goes into the last layer: for the normalised output
// theta_j = out_j (upper_j - lower_j) + lower_j, so its row j is scaled by (upper_j - lower_j) and
// lower_j added to its bias. The folding runs in double; bf16 then rounds every weight (not the
// biases) to the nearest bf16, so the stored values are exactly the ones the engine multiplies.
#pragma once

#include <map>
#include <string>

#include "nn/net/joint_output.h"
#include "runtime/inference_model.h"

namespace transteleop {

// A generator's parameters and buffers by their TransteleopNet names ("enc.conv0.conv.weight",
// "enc.conv0.bn.running_var", "stn.loc1.weight", ...), as params() and buffers() give them.
using NamedTensors = std::map<std::string, const Tensor*>;

struct ExportOptions {
  ModelPrecision precision = ModelPrecision::kFp32;
  double bn_eps = 1e-5;  // nn/layers/batch_norm.h's default, which every block uses
};

// Folds `tensors` of a generator built with `net` into the inference model; info's joint names and
// limits must have joint_map.joints() entries. Throws Error naming the first missing tensor, a shape
// that does not match `net`, or a non-finite value.
InferenceModel fold_transteleop(const TransteleopConfig& net, const NamedTensors& tensors,
                                const JointOutputMap& joint_map, ModelInfo info,
                                const ExportOptions& options = {});

// Rounds every weight (not the biases) to bf16 in place and marks the model bf16.
void round_weights_to_bf16(InferenceModel* model);

}  // namespace transteleop
