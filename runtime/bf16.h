// bf16 values held as the upper 16 bits of an fp32 value: widening one back, and rounding fp32
// values to bf16 in place (round to nearest even), which the bf16 model weights and the emulated
// bf16 path's layer inputs both need.
#pragma once

#include <cstdint>
#include <cstring>

#include "nn/kernels/gemm.h"

namespace transteleop {

inline float bf16_to_float(uint16_t h) {
  const uint32_t u = uint32_t(h) << 16;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// x[0, n) becomes its bf16-rounded values (bf16-exact fp32); bits: n values of scratch.
inline void round_to_bf16_in_place(float* x, int64_t n, uint16_t* bits) {
  convert_to_bf16(x, n, bits);
  for (int64_t i = 0; i < n; ++i) x[i] = bf16_to_float(bits[i]);
}

}  // namespace transteleop
