// The single-frame inference engine: runs a frozen model (runtime/model_file.h) on one network
// input at a time, on nn/'s forward kernels, at the precision of the file.
//
// Every buffer, kernel primitive and bf16 weight copy is made at construction, which also runs one
// warm-up frame, so run() allocates nothing (tests/runtime/engine_test.cc checks it).
// bf16 models: where the CPU has AVX512-BF16 (or AMX), the products take bf16 operands (oneDNN's
// bf16 kernels, vdpbf16ps in the Winograd convs and gemv) with fp32 accumulation; elsewhere (or
// when forced) they are emulated: the same bf16-rounded operands multiplied in fp32, which
// computes the same products up to the order of the fp32 sums.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "runtime/inference_model.h"

namespace transteleop {

struct EngineOptions {
  int threads = 1;
  bool force_bf16_emulation = false;  // a bf16 model runs the emulated path on any CPU (tests)
  // The 3x3 stride-1 convs (the residual blocks'; input channels a multiple of 16, output of 32)
  // on Winograd F(2x2, 3x3) with weights transformed once (nn/kernels/winograd_frozen.h); false:
  // on oneDNN's direct kernels like the other convs.
  bool winograd = true;
  // Time every layer of every run() (steady_clock around each; no allocation), for
  // layer_timings().
  bool profile = false;
};

// One layer's share of the frames run with EngineOptions::profile.
struct LayerTiming {
  std::string name;    // the model's layer name ("enc.res0.branch1"), or "stn.sample", "residual add"
  std::string kernel;  // what ran it: "Winograd F(2x2,3x3) fp32", "oneDNN", "direct loops", "gemv bf16 native", ...
  double mean_ms = 0;  // per frame
};

// Whether this CPU has native bf16 dot products (AVX512-BF16 or AMX-BF16).
bool cpu_has_native_bf16();

class InferenceEngine {
 public:
  explicit InferenceEngine(InferenceModel model, const EngineOptions& options = {});
  ~InferenceEngine();
  InferenceEngine(const InferenceEngine&) = delete;
  InferenceEngine& operator=(const InferenceEngine&) = delete;

  // input: the (S, S) network input, row-major, in [-1, 1]; joints_rad: J values, written, in
  // model().info.joint_names order.
  void run(const float* input, float* joints_rad);

  // The model's info and structure. Its layers' weights have moved into the engine's kernels (the
  // linear layers' onto large pages), so their `weight` tensors here are empty.
  const InferenceModel& model() const;
  // "fp32", "bf16 (native AVX512-BF16)" or "bf16 (emulated: ...)".
  std::string precision_description() const;
  bool bf16_emulated() const;
  int threads() const;
  // How many convs run on Winograd (EngineOptions::winograd).
  int winograd_layers() const;
  // Per-layer mean time of the frames run since construction (the warm-up frame not counted), in
  // run order; empty unless EngineOptions::profile.
  std::vector<LayerTiming> layer_timings() const;
  // The STN-warped input of the last run (1, 1, S, S), or null without the STN.
  const Tensor* warped_input() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace transteleop
