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
inline float widen1(float w) { return w; }
inline float widen1(uint16_t w) { return bf16_to_float(w); }
inline v16f load_w(const float* p) { return load16(p); }
inline v16f load_w(const uint16_t* p) { return widen16(p); }

// Rows [o, o + R) at once, two accumulators a row, 32 columns a step: R streams of weights in
// flight, which a core reads faster than one (docs/performance.md).
template <int R, typename T>
inline void dot_rows(const T* W, const float* x, const float* bias, int64_t cols, int64_t o,
                     float* y) {
  const T* w[R];
  for (int r = 0; r < R; ++r) w[r] = W + (o + r) * cols;
  v16f a[R][2] = {};
  int64_t i = 0;
  for (; i + 32 <= cols; i += 32) {
    const v16f x0 = load16(x + i), x1 = load16(x + i + 16);
    for (int r = 0; r < R; ++r) {
      a[r][0] += load_w(w[r] + i) * x0;
      a[r][1] += load_w(w[r] + i + 16) * x1;
    }
  }
  for (int r = 0; r < R; ++r) {
    float s = hsum(a[r][0] + a[r][1]);
    for (int64_t k = i; k < cols; ++k) s += widen1(w[r][k]) * x[k];
    y[o + r] = bias[o + r] + s;
  }
}

template <typename T>
void gemv(const T* W, const float* x, const float* bias, int64_t cols, int64_t row0, int64_t row1,
          float* y) {
  int64_t o = row0;
  for (; o + 4 <= row1; o += 4) dot_rows<4>(W, x, bias, cols, o, y);
  for (; o < row1; ++o) dot_rows<1>(W, x, bias, cols, o, y);
}

template <int R>
__attribute__((target("avx512f,avx512bf16"))) inline void dot_rows_bf16(
    const uint16_t* W, const uint16_t* xb, const float* bias, int64_t cols, int64_t o, float* y) {
  const uint16_t* w[R];
  for (int r = 0; r < R; ++r) w[r] = W + (o + r) * cols;
  __m512 a[R][2];
  for (int r = 0; r < R; ++r) a[r][0] = a[r][1] = _mm512_setzero_ps();
  int64_t i = 0;
  // 32 bf16 pairs per vdpbf16ps: two a step per row, into two accumulators.
  for (; i + 64 <= cols; i += 64) {
    const __m512bh x0 = (__m512bh)_mm512_loadu_si512(xb + i);
    const __m512bh x1 = (__m512bh)_mm512_loadu_si512(xb + i + 32);
    for (int r = 0; r < R; ++r) {
      a[r][0] = _mm512_dpbf16_ps(a[r][0], (__m512bh)_mm512_loadu_si512(w[r] + i), x0);
      a[r][1] = _mm512_dpbf16_ps(a[r][1], (__m512bh)_mm512_loadu_si512(w[r] + i + 32), x1);
    }
  }
  for (; i + 32 <= cols; i += 32) {
    const __m512bh x0 = (__m512bh)_mm512_loadu_si512(xb + i);
    for (int r = 0; r < R; ++r)
      a[r][0] = _mm512_dpbf16_ps(a[r][0], (__m512bh)_mm512_loadu_si512(w[r] + i), x0);
  }
  for (int r = 0; r < R; ++r) {
    alignas(64) float lanes[16];
    _mm512_store_ps(lanes, _mm512_add_ps(a[r][0], a[r][1]));
    float s = 0;
    for (float v : lanes) s += v;
    for (int64_t k = i; k < cols; ++k) s += bf16_to_float(w[r][k]) * bf16_to_float(xb[k]);
    y[o + r] = bias[o + r] + s;
  }
}

}  // namespace

void gemv_f32(const float* W, const float* x, const float* bias, int64_t cols, int64_t row0,
              int64_t row1, float* y) {
  gemv(W, x, bias, cols, row0, row1, y);
}

void gemv_bf16_emulated(const uint16_t* W, const float* x, const float* bias, int64_t cols,
                        int64_t row0, int64_t row1, float* y) {
  gemv(W, x, bias, cols, row0, row1, y);
}

__attribute__((target("avx512f,avx512bf16"))) void gemv_bf16_native(
    const uint16_t* W, const uint16_t* xb, const float* bias, int64_t cols, int64_t row0,
    int64_t row1, float* y) {
  int64_t o = row0;
  for (; o + 4 <= row1; o += 4) dot_rows_bf16<4>(W, xb, bias, cols, o, y);
  for (; o < row1; ++o) dot_rows_bf16<1>(W, xb, bias, cols, o, y);
}

}  // namespace transteleop
