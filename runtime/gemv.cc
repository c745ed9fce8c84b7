#include "runtime/gemv.h"

#include <immintrin.h>

#include <cstring>

#include "runtime/bf16.h"

namespace transteleop {

namespace {

// 16 floats: one AVX-512 register, or two AVX2 ones, as the build's -march allows.
typedef float v16f __attribute__((vector_size(64), aligned(4)));
typedef uint32_t v16u __attribute__((vector_size(64), aligned(4)));
typedef uint16_t v16h __attribute__((vector_size(32), aligned(2)));

inline v16f load16(const float* p) {
  v16f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline v16f widen16(const uint16_t* p) {
  v16h h;
  std::memcpy(&h, p, sizeof h);
  const v16u u = __builtin_convertvector(h, v16u) << 16;
  v16f f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}
inline float hsum(v16f v) {
  float s = 0;
  for (int k = 0; k < 16; ++k) s += v[k];
  return s;
}
// One row's dot product with 4 independent accumulators (the FMA latency), 64 columns a step.
template <typename LoadW, typename W1>
inline float dot_row(LoadW load_w, W1 w1, const float* x, int64_t cols) {
  v16f a0 = {}, a1 = {}, a2 = {}, a3 = {};
  int64_t i = 0;
  for (; i + 64 <= cols; i += 64) {
    a0 += load_w(i) * load16(x + i);
    a1 += load_w(i + 16) * load16(x + i + 16);
    a2 += load_w(i + 32) * load16(x + i + 32);
    a3 += load_w(i + 48) * load16(x + i + 48);
  }
  for (; i + 16 <= cols; i += 16) a0 += load_w(i) * load16(x + i);
  float s = hsum((a0 + a1) + (a2 + a3));
  for (; i < cols; ++i) s += w1(i) * x[i];
  return s;
}

}  // namespace

void gemv_f32(const float* W, const float* x, const float* bias, int64_t cols, int64_t row0,
              int64_t row1, float* y) {
  for (int64_t o = row0; o < row1; ++o) {
    const float* w = W + o * cols;
    y[o] = bias[o] + dot_row([&](int64_t i) { return load16(w + i); }, [&](int64_t i) { return w[i]; }, x, cols);
  }
}

void gemv_bf16_emulated(const uint16_t* W, const float* x, const float* bias, int64_t cols,
                        int64_t row0, int64_t row1, float* y) {
  for (int64_t o = row0; o < row1; ++o) {
    const uint16_t* w = W + o * cols;
    y[o] = bias[o] + dot_row([&](int64_t i) { return widen16(w + i); }, [&](int64_t i) { return bf16_to_float(w[i]); },
                             x, cols);
  }
}

__attribute__((target("avx512f,avx512bf16"))) void gemv_bf16_native(
    const uint16_t* W, const uint16_t* xb, const float* bias, int64_t cols, int64_t row0,
    int64_t row1, float* y) {
  for (int64_t o = row0; o < row1; ++o) {
    const uint16_t* w = W + o * cols;
    __m512 a0 = _mm512_setzero_ps(), a1 = _mm512_setzero_ps();
    int64_t i = 0;
    // 32 bf16 pairs per vdpbf16ps: two per step for two accumulators.
    for (; i + 64 <= cols; i += 64) {
      a0 = _mm512_dpbf16_ps(a0, (__m512bh)_mm512_loadu_si512(w + i), (__m512bh)_mm512_loadu_si512(xb + i));
      a1 = _mm512_dpbf16_ps(a1, (__m512bh)_mm512_loadu_si512(w + i + 32),
                            (__m512bh)_mm512_loadu_si512(xb + i + 32));
    }
    for (; i + 32 <= cols; i += 32)
      a0 = _mm512_dpbf16_ps(a0, (__m512bh)_mm512_loadu_si512(w + i), (__m512bh)_mm512_loadu_si512(xb + i));
    alignas(64) float lanes[16];
    _mm512_store_ps(lanes, _mm512_add_ps(a0, a1));
    float s = 0;
    for (float v : lanes) s += v;
    for (; i < cols; ++i) s += bf16_to_float(w[i]) * bf16_to_float(xb[i]);
    y[o] = bias[o] + s;
  }
}

}  // namespace transteleop
