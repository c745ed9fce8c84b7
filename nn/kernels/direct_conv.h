// Direct stride-1, unpadded convolution for thin layers (fewer than 16 channels on a side: the
// decoder's 32 -> 1 channel 7x7 output conv, the encoder's 1 -> 32 first conv, the STN's), where
// im2col + GEMM degenerates into a matrix-vector product streaming a k*k times larger lowering
// through memory. One image at a time, AVX-512 (16 lanes) or AVX2 + FMA (8 lanes), accumulators
// held in registers:
//   forward         y[o][oh][ow]   = sum_{c,i,j} W[o][c][i][j] x[c][oh + i][ow + j]
//   backward data   dx = the forward of dy zero-padded by k - 1 on every side, with the kernel
//                   flipped and in/out channels swapped: Wt[c][o][i][j] = W[o][c][k-1-i][k-1-j]
//   backward wts    dW[o][c][i][j] += sum_{oh,ow} dy[o][oh][ow] x[c][oh + i][ow + j]
// x: (C, H, W); y, dy: (O, OH, OW), OH = H - k + 1, OW = W - k + 1; W: (O, C, k, k).
// Summation orders are fixed, so results do not depend on threads or timing.
#pragma once

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#define TT_HAVE_DIRECT_CONV 1
#include <immintrin.h>

#include <algorithm>
#include <cstdint>

namespace transteleop {

namespace direct_conv_detail {
// The vector operations the kernels use, on the widest ISA the build targets. kSegmentVectors:
// vectors per output-row segment (accumulators + loads + the weight broadcast fit the 32 zmm /
// 16 ymm registers).
#if defined(__AVX512F__)
constexpr int kLanes = 16, kSegmentVectors = 4;
using Vec = __m512;
using Mask = __mmask16;
inline Mask tail_mask(int n) { return n >= 16 ? Mask(0xffff) : Mask((1u << n) - 1); }
inline Vec load(Mask m, const float* p) { return _mm512_maskz_loadu_ps(m, p); }
inline Vec load(const float* p) { return _mm512_loadu_ps(p); }
inline void store(Mask m, float* p, Vec v) { _mm512_mask_storeu_ps(p, m, v); }
inline void store(float* p, Vec v) { _mm512_storeu_ps(p, v); }
inline Vec zero() { return _mm512_setzero_ps(); }
inline Vec broadcast(float f) { return _mm512_set1_ps(f); }
inline Vec fmadd(Vec a, Vec b, Vec c) { return _mm512_fmadd_ps(a, b, c); }
#else
constexpr int kLanes = 8, kSegmentVectors = 6;
using Vec = __m256;
using Mask = __m256i;
// Lanes below n active (masked-out lanes are neither read nor written, so no fault past an end).
inline Mask tail_mask(int n) {
  return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
}
inline Vec load(Mask m, const float* p) { return _mm256_maskload_ps(p, m); }
inline Vec load(const float* p) { return _mm256_loadu_ps(p); }
inline void store(Mask m, float* p, Vec v) { _mm256_maskstore_ps(p, m, v); }
inline void store(float* p, Vec v) { _mm256_storeu_ps(p, v); }
inline Vec zero() { return _mm256_setzero_ps(); }
inline Vec broadcast(float f) { return _mm256_set1_ps(f); }
inline Vec fmadd(Vec a, Vec b, Vec c) { return _mm256_fmadd_ps(a, b, c); }
#endif
constexpr int kSegmentColumns = kLanes * kSegmentVectors;
}  // namespace direct_conv_detail

struct DirectConvGeometry {
  int channels, height, width;  // input image (C, H, W)
  int out_channels, kernel;
  int out_height() const { return height - kernel + 1; }
  int out_width() const { return width - kernel + 1; }
};

namespace direct_conv_detail {
// One output row segment of NV vectors at (o, oh, ow0); NV is a template parameter so the
// accumulators live in registers. Only the last vector can be partial (kPartial): the others
// use plain loads, since AVX2's masked loads (vmaskmovps) run at half their rate or less on
// Zen 3 (docs/performance.md).
template <int NV, bool kPartial>
inline void forward_segment(const DirectConvGeometry& g, const float* x, const float* W, float* y, int o,
                            int oh, int ow0, int OW) {
  const int k = g.kernel;
  const int64_t in_plane = int64_t(g.height) * g.width;
  const Mask last = tail_mask(OW - ow0 - kLanes * (NV - 1));
  Vec acc[NV];
  for (int v = 0; v < NV; ++v) acc[v] = zero();
  for (int c = 0; c < g.channels; ++c)
    for (int i = 0; i < k; ++i) {
      const float* xr = x + c * in_plane + int64_t(oh + i) * g.width + ow0;
      const float* w = W + ((int64_t(o) * g.channels + c) * k + i) * k;
      for (int j = 0; j < k; ++j) {
        // The NV loads first, then the FMAs: faster than the interleaved order on the output
        // conv and its adjoint (GCC 12). Several output channels per segment sharing the loads
        // were slower (at 4 and 8).
        Vec xv[NV];
        for (int v = 0; v < NV; ++v)
          xv[v] = kPartial && v == NV - 1 ? load(last, xr + j + kLanes * v) : load(xr + j + kLanes * v);
        const Vec wv = broadcast(w[j]);
        for (int v = 0; v < NV; ++v) acc[v] = fmadd(wv, xv[v], acc[v]);
      }
    }
  for (int v = 0; v < NV; ++v) {
    if (kPartial && v == NV - 1)
      store(last, y + kLanes * v, acc[v]);
    else
      store(y + kLanes * v, acc[v]);
  }
}

// forward_segment<nv, partial> for a run-time nv in [1, NV].
template <int NV>
inline void forward_segment_of(int nv, bool partial, const DirectConvGeometry& g, const float* x, const float* W,
                               float* y, int o, int oh, int ow0, int OW) {
  if (nv >= NV) {
    if (partial) return forward_segment<NV, true>(g, x, W, y, o, oh, ow0, OW);
    return forward_segment<NV, false>(g, x, W, y, o, oh, ow0, OW);
  }
  if constexpr (NV > 1) forward_segment_of<NV - 1>(nv, partial, g, x, W, y, o, oh, ow0, OW);
}
}  // namespace direct_conv_detail

// y = conv(x) for one image (overwritten; no bias). Output rows in segments of up to
// kSegmentVectors vectors (64 columns on AVX-512, 48 on AVX2), the last vector masked.
inline void direct_conv_forward(const DirectConvGeometry& g, const float* x, const float* W, float* y) {
  using namespace direct_conv_detail;
  const int OH = g.out_height(), OW = g.out_width();
  const int64_t out_plane = int64_t(OH) * OW;
  for (int o = 0; o < g.out_channels; ++o)
    for (int oh = 0; oh < OH; ++oh)
      for (int ow0 = 0; ow0 < OW; ow0 += kSegmentColumns) {
        float* yr = y + o * out_plane + int64_t(oh) * OW + ow0;
        const int cols = std::min(OW - ow0, kSegmentColumns);
        forward_segment_of<kSegmentVectors>((cols + kLanes - 1) / kLanes, cols % kLanes != 0, g, x, W, yr, o, oh,
                                            ow0, OW);
      }
}

// The flipped, channel-swapped kernel of the backward-data pass: Wt (C, O, k, k).
inline void direct_conv_flip_weights(const DirectConvGeometry& g, const float* W, float* Wt) {
  const int k = g.kernel;
  for (int o = 0; o < g.out_channels; ++o)
    for (int c = 0; c < g.channels; ++c)
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j)
          Wt[((int64_t(c) * g.out_channels + o) * k + (k - 1 - i)) * k + (k - 1 - j)] =
              W[((int64_t(o) * g.channels + c) * k + i) * k + j];
}

// The geometry of the backward-data pass run as a forward (input: dy padded by k - 1).
inline DirectConvGeometry direct_conv_adjoint(const DirectConvGeometry& g) {
  return {g.out_channels, g.out_height() + 2 * (g.kernel - 1), g.out_width() + 2 * (g.kernel - 1), g.channels,
          g.kernel};
}

// dy (O, OH, OW) zero-padded by k - 1 on every side into dyp (O, OH + 2k - 2, OW + 2k - 2).
inline void direct_conv_pad(const DirectConvGeometry& g, const float* dy, float* dyp) {
  const int p = g.kernel - 1, OH = g.out_height(), OW = g.out_width();
  const int PH = OH + 2 * p, PW = OW + 2 * p;
  std::fill(dyp, dyp + int64_t(g.out_channels) * PH * PW, 0.f);
  for (int o = 0; o < g.out_channels; ++o)
    for (int oh = 0; oh < OH; ++oh)
      std::copy(dy + (int64_t(o) * OH + oh) * OW, dy + (int64_t(o) * OH + oh + 1) * OW,
                dyp + (int64_t(o) * PH + oh + p) * PW + p);
}

namespace direct_conv_detail {
// dW[o][c][i][j0 + j] += sum_{oh, ow} dy[o][oh][ow] x[c][oh + i][ow + j0 + j], j < NJ: NJ dot
// products sharing each dy load, per-lane partial sums reduced at the end. NJ is a template
// parameter so the accumulators stay in registers (a run-time count spilled them to the stack
// at every step).
template <int NJ>
inline void weight_row(const DirectConvGeometry& g, const float* x, const float* dy, float* dw, int o, int c, int i,
                       int j0) {
  const int OH = g.out_height(), OW = g.out_width();
  const int64_t in_plane = int64_t(g.height) * g.width, out_plane = int64_t(OH) * OW;
  Vec acc[NJ];
  for (int j = 0; j < NJ; ++j) acc[j] = zero();
  for (int oh = 0; oh < OH; ++oh) {
    const float* dyr = dy + o * out_plane + int64_t(oh) * OW;
    const float* xr = x + c * in_plane + int64_t(oh + i) * g.width + j0;
    int ow = 0;
    for (; ow + kLanes <= OW; ow += kLanes) {  // plain loads (see forward_segment)
      const Vec d = load(dyr + ow);
      for (int j = 0; j < NJ; ++j) acc[j] = fmadd(d, load(xr + ow + j), acc[j]);
    }
    if (ow < OW) {
      const Mask m = tail_mask(OW - ow);
      const Vec d = load(m, dyr + ow);
      for (int j = 0; j < NJ; ++j) acc[j] = fmadd(d, load(m, xr + ow + j), acc[j]);
    }
  }
  for (int j = 0; j < NJ; ++j) {
    float lanes[kLanes];  // (GCC 12 warns inside _mm512_reduce_add_ps)
    store(lanes, acc[j]);
    float sum = 0;
    for (float v : lanes) sum += v;
    dw[j] += sum;
  }
}

// weight_row<nj> for a run-time nj in [1, NJ].
template <int NJ>
inline void weight_row_of(int nj, const DirectConvGeometry& g, const float* x, const float* dy, float* dw, int o,
                          int c, int i, int j0) {
  if (nj >= NJ) return weight_row<NJ>(g, x, dy, dw, o, c, i, j0);
  if constexpr (NJ > 1) weight_row_of<NJ - 1>(nj, g, x, dy, dw, o, c, i, j0);
}
}  // namespace direct_conv_detail

// dW += the weight gradient of one image, kernel rows in runs of up to 8 taps.
inline void direct_conv_backward_weights(const DirectConvGeometry& g, const float* x, const float* dy, float* dW) {
  using namespace direct_conv_detail;
  constexpr int kMaxRun = 8;
  const int k = g.kernel;
  for (int o = 0; o < g.out_channels; ++o)
    for (int c = 0; c < g.channels; ++c)
      for (int i = 0; i < k; ++i)
        for (int j0 = 0; j0 < k; j0 += kMaxRun) {
          float* dw = dW + ((int64_t(o) * g.channels + c) * k + i) * k + j0;
          weight_row_of<kMaxRun>(std::min(kMaxRun, k - j0), g, x, dy, dw, o, c, i, j0);
        }
}

}  // namespace transteleop

#endif  // __AVX512F__ || (__AVX2__ && __FMA__)
