// The folded inference model (runtime/inference_model.h) as an ONNX model (docs/onnx_export.md),
// so other runtimes (ONNX Runtime, TensorRT, ...) can run the same path as our engine.
//   input "input"       float (1, 1, S, S): the hand crop in [-1, 1] (render/hand_crop.h)
//   output "joints_rad" float (1, J): the joint angles in model.info.joint_names order
// Opset 16 of the default domain, the first with GridSample; ONNX 1.12 (Debian 12) has no
// AffineGrid, so the STN's sampling grid is a constant (S*S, 3) matrix of (u, v, 1) rows times
// theta^T (MatMul), reshaped to (1, S, S, 2). Weights are stored as fp32 initializers (a bf16
// model's weights are bf16-exact fp32 values). The joint names and limits, the config digest,
// the source checkpoint and the precision are the model's metadata_props.
#pragma once

#include <string>

#include "runtime/inference_model.h"

namespace transteleop {

constexpr int kOnnxOpset = 16;
constexpr const char* kOnnxInputName = "input";
constexpr const char* kOnnxOutputName = "joints_rad";

// Writes `model` to `path` (through a temporary file renamed into place). Throws Error when the
// layer list is not expected_layers(model.net) with weights of those shapes (naming the layer),
// when the model is beyond protobuf's 2 GiB message limit, or when the file cannot be written.
void write_onnx(const InferenceModel& model, const std::string& path);

}  // namespace transteleop
