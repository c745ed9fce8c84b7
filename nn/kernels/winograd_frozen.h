// A 3x3, stride-1 convolution of one image by Winograd F(2x2, 3x3), for weights that do not
// change (inference at batch 1). The 4x4 transformed weights are made once, at construction, and
// packed in the order the products read them, so a frame streams each of them once: 16/9 of the
// direct weights' bytes for 2.25x fewer multiplications. Reflection padding of the input (0 or 1
// pixel) is fused into the input transform.
//
// Precisions:
//   kF32          fp32 throughout.
//   kBf16Emulated the transformed weights and input tiles rounded to bf16, multiplied in fp32:
//                 the products of kBf16Native up to the order of the fp32 sums.
//   kBf16Native   the same bf16 operands on AVX512-BF16 dot products, fp32 accumulation (only
//                 where the CPU has them).
// Every buffer is made at construction: forward() allocates nothing.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/large_page_buffer.h"
#include "core/thread_pool.h"
#include "nn/tensor.h"

namespace transteleop {

class FrozenWinograd3x3 {
 public:
  enum class Precision { kF32, kBf16Emulated, kBf16Native };

  // Whether the kernel takes a conv of C -> O channels on (H, W) inputs padded by reflect_pad; if
  // not, why (for the caller's log and tests).
  static bool supports(int C, int O, int H, int W, int reflect_pad, std::string* why = nullptr);

  // Whether this CPU runs Precision::kBf16Native (AVX512-BF16).
  static bool native_bf16_available();

  // weight (O, C, 3, 3) and bias (O) of a conv on (1, C, H, W) inputs, reflection-padded by
  // reflect_pad (0 or 1) on each side. Error when !supports(...) or kBf16Native without the CPU's
  // support.
  FrozenWinograd3x3(const Tensor& weight, const Tensor& bias, int H, int W, int reflect_pad,
                    Precision precision);

  int out_h() const { return Ho_; }
  int out_w() const { return Wo_; }
  Precision precision() const { return precision_; }

  // x (1, C, H, W) -> y (1, O, out_h(), out_w()), both NCHW, y written in full.
  void forward(ThreadPool* pool, const float* x, float* y);

 private:
  void input_transform(ThreadPool* pool, const float* x);
  void products(ThreadPool* pool);
  void output_transform(ThreadPool* pool, float* y);

  int C_, O_, H_, W_, pad_, Hp_, Wp_, Ho_, Wo_, th_, tw_, T_;
  Precision precision_;
  // Transformed weights: fp32 [16][O/32][C][32], or bf16 [16][O/32][C/2][32][2] (a pair of input
  // channels a 32-bit lane, as vdpbf16ps reads them).
  LargePageBuffer<float> U_;
  LargePageBuffer<uint16_t> U16_;
  std::vector<float> bias_;
  std::vector<float> xt_;       // the padded input, channels last (Hp, Wp, C)
  std::vector<float> V_;        // transformed input tiles [16][T][C]
  std::vector<uint16_t> V16_;   // the same rounded to bf16 (kBf16Native)
  std::vector<float> M_;        // the 16 products [16][T][O]
};

}  // namespace transteleop
