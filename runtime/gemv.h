// Matrix-vector products for the engine's fully connected layers at batch 1, where every weight is
// read once per frame and the product streams the matrix from memory:
//   y[o] = bias[o] + sum_i W[o][i] x[i],   W (rows, cols) row-major, rows [row0, row1).
// fp32 weights, or bf16 weights (the upper halves of fp32 values) in two forms: emulated (x must be
// bf16-exact; each weight is widened to fp32 and multiplied in fp32) and native (AVX512-BF16
// vdpbf16ps on bf16 x and W with fp32 accumulation; only where cpu_has_native_bf16()). Allocation
// free; the caller splits the rows over its threads.
#pragma once

#include <cstdint>

namespace transteleop {

void gemv_f32(const float* W, const float* x, const float* bias, int64_t cols, int64_t row0,
              int64_t row1, float* y);
void gemv_bf16_emulated(const uint16_t* W, const float* x, const float* bias, int64_t cols,
                        int64_t row0, int64_t row1, float* y);
// x_bf16: x rounded to bf16 (cols values, the row stride of W).
void gemv_bf16_native(const uint16_t* W, const uint16_t* x_bf16, const float* bias, int64_t cols,
                      int64_t row0, int64_t row1, float* y);

}  // namespace transteleop
