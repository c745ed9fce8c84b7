// Lowering a convolution to a matrix product. For one image x (C, H, W), a kernel (kh, kw),
// stride s and zero padding p, column matrix row r = (c, i, j) and column q = (oh, ow) hold
//   col[r][q] = x[c][oh*s - p + i][ow*s - p + j]   (0 outside the image),
// so conv(x) = W (Cout, C*kh*kw) * col. col has row stride ld (images can sit side by side).
// col2im is the adjoint: it adds every col entry back to the pixel it came from.
// The _rows variants lower only output rows [oh0, oh1) (column q = (oh - oh0, ow)), so a large
// lowering can be done in tiles that stay in cache.
#pragma once

#include <algorithm>
#include <cstdint>
#include <type_traits>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace transteleop {

struct ConvGeometry {
  int channels, height, width;  // input image (C, H, W)
  int kernel, stride, pad;
  int out_height, out_width;
  int64_t rows() const { return int64_t(channels) * kernel * kernel; }
  int64_t cols() const { return int64_t(out_height) * out_width; }
};

// Output columns ow whose input column ow*s - p + j lies inside [0, width): [lo, hi).
inline void valid_range(int j, int stride, int pad, int width, int out_width, int* lo, int* hi) {
  // ow*s - p + j >= 0  <=>  ow >= ceil((p - j) / s);  ow*s - p + j < width  <=>  ow < ceil((width + p - j) / s)
  const int a = pad - j, b = width + pad - j;
  *lo = a <= 0 ? 0 : (a + stride - 1) / stride;
  *hi = b <= 0 ? 0 : (b + stride - 1) / stride;
  if (*hi > out_width) *hi = out_width;
  if (*lo > *hi) *lo = *hi;
}

namespace im2col_detail {
// Stride 2 along a row: out[q] = r[2q] (gather) and r[2q] += in[q] (scatter-add) for q in [lo, hi),
// where r[2q] stays inside the row r[first, last]. Blocks of 8 move through AVX2 registers: 16
// consecutive row values are loaded, and the even ones taken (or the odd ones of the 16 starting
// one earlier, for the row's last block); the scatter-add adds zeros to the other 8, so each
// value receives the same sum as before. Scalar loops otherwise (and for the remainder).
#if defined(__AVX2__)
inline __m256 even_lanes(__m256 a, __m256 b) {  // a0 a2 a4 a6 b0 b2 b4 b6
  const __m256 t = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0));  // a0 a2 b0 b2 | a4 a6 b4 b6
  return _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(t), _MM_SHUFFLE(3, 1, 2, 0)));
}
inline __m256 odd_lanes(__m256 a, __m256 b) {
  const __m256 t = _mm256_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1));
  return _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(t), _MM_SHUFFLE(3, 1, 2, 0)));
}
#endif

// r[k] is the image row's column k + d for some offset d, and [first, last] the range of k that
// lies inside the row; the caller keeps every r[2q] it asks for, q in [lo, hi), inside it.
template <typename T>
void gather_stride2(const T* r, int64_t first, int64_t last, int lo, int hi, T* out) {
  int q = lo;
#if defined(__AVX2__)
  if constexpr (std::is_same_v<T, float>) {
    for (; q + 8 <= hi; q += 8) {
      const int64_t i = 2 * int64_t(q);
      if (i + 15 <= last) {
        _mm256_storeu_ps(out + q, even_lanes(_mm256_loadu_ps(r + i), _mm256_loadu_ps(r + i + 8)));
      } else if (i - 1 >= first) {
        _mm256_storeu_ps(out + q, odd_lanes(_mm256_loadu_ps(r + i - 1), _mm256_loadu_ps(r + i + 7)));
      } else {
        break;
      }
    }
  }
#endif
  for (; q < hi; ++q) out[q] = r[2 * int64_t(q)];
}

template <typename T>
void scatter_add_stride2(const T* in, int64_t first, int64_t last, int lo, int hi, T* r) {
  int q = lo;
#if defined(__AVX2__)
  if constexpr (std::is_same_v<T, float>) {
    const __m256 z = _mm256_setzero_ps();
    for (; q + 8 <= hi; q += 8) {
      const int64_t i = 2 * int64_t(q);
      const __m256 v = _mm256_loadu_ps(in + q);
      // v interleaved with zeros: a = v0 0 v1 0 v2 0 v3 0, b = v4 0 v5 0 v6 0 v7 0.
      const __m256 lo4 = _mm256_unpacklo_ps(v, z), hi4 = _mm256_unpackhi_ps(v, z);  // v0 0 v1 0 | v4 0 v5 0
      __m256 a = _mm256_permute2f128_ps(lo4, hi4, 0x20), b = _mm256_permute2f128_ps(lo4, hi4, 0x31);
      int64_t at;
      if (i + 15 <= last) {
        at = i;
      } else if (i - 1 >= first) {
        at = i - 1;  // v in the odd lanes: each vector rotated up by one lane, its last lane
        // (a zero) to the front: 0 v0 0 v1 0 v2 0 v3 | 0 v4 0 v5 0 v6 0 v7.
        const __m256i up = _mm256_setr_epi32(7, 0, 1, 2, 3, 4, 5, 6);
        a = _mm256_permutevar8x32_ps(a, up), b = _mm256_permutevar8x32_ps(b, up);
      } else {
        break;
      }
      _mm256_storeu_ps(r + at, _mm256_add_ps(_mm256_loadu_ps(r + at), a));
      _mm256_storeu_ps(r + at + 8, _mm256_add_ps(_mm256_loadu_ps(r + at + 8), b));
    }
  }
#endif
  for (; q < hi; ++q) r[2 * int64_t(q)] += in[q];
}

// The three kernel columns of a 3x3, stride-2, pad-1 lowering added into one image row at once
// (in0, in1, in2: the rows for j = 0, 1, 2 at one (c, i, oh); W image columns, OW = (W + 1) / 2
// lowered ones): even column 2m gets in1[m]; odd column 2m + 1 gets in0[m + 1], then in2[m]. That
// is the order of one j after the other, so each pixel gets the same sums as the generic loop,
// with one read-modify-write of the row instead of three (and no store-to-load stalls between
// them).
inline void scatter_add_k3s2p1(const float* in0, const float* in1, const float* in2, int OW, int W, float* xr) {
  int m = 0;
#if defined(__AVX2__)
  const __m256 z = _mm256_setzero_ps();
  for (; 2 * m + 15 <= W - 1 && m + 8 <= OW; m += 8) {
    const __m256 e = _mm256_loadu_ps(in1 + m), o2 = _mm256_loadu_ps(in2 + m);
    __m256 o0 = _mm256_loadu_ps(in0 + m + 1);  // lane 7 is in0[m + 8]: past the row when m + 8 == OW
    if (m + 8 == OW) o0 = _mm256_blend_ps(o0, z, 0x80);
    const __m256 l1 = _mm256_unpacklo_ps(e, o0), h1 = _mm256_unpackhi_ps(e, o0);
    const __m256 l2 = _mm256_unpacklo_ps(z, o2), h2 = _mm256_unpackhi_ps(z, o2);
    float* r = xr + 2 * m;
    const __m256 a = _mm256_add_ps(_mm256_loadu_ps(r), _mm256_permute2f128_ps(l1, h1, 0x20));
    const __m256 b = _mm256_add_ps(_mm256_loadu_ps(r + 8), _mm256_permute2f128_ps(l1, h1, 0x31));
    _mm256_storeu_ps(r, _mm256_add_ps(a, _mm256_permute2f128_ps(l2, h2, 0x20)));
    _mm256_storeu_ps(r + 8, _mm256_add_ps(b, _mm256_permute2f128_ps(l2, h2, 0x31)));
  }
#endif
  for (; m < OW; ++m) {
    if (2 * m < W) xr[2 * m] += in1[m];
    if (2 * m + 1 < W) {
      if (m + 1 < OW) xr[2 * m + 1] += in0[m + 1];
      xr[2 * m + 1] += in2[m];
    }
  }
}
}  // namespace im2col_detail

template <typename T>
void im2col_rows(const ConvGeometry& g, const T* x, int oh0, int oh1, T* col, int64_t ld) {
  for (int c = 0; c < g.channels; ++c)
    for (int i = 0; i < g.kernel; ++i)
      for (int j = 0; j < g.kernel; ++j) {
        T* row = col + ((int64_t(c) * g.kernel + i) * g.kernel + j) * ld;
        const T* xc = x + int64_t(c) * g.height * g.width;
        int lo, hi;
        valid_range(j, g.stride, g.pad, g.width, g.out_width, &lo, &hi);
        for (int oh = oh0; oh < oh1; ++oh) {
          const int h = oh * g.stride - g.pad + i;
          T* out = row + int64_t(oh - oh0) * g.out_width;
          if (h < 0 || h >= g.height) {
            std::fill(out, out + g.out_width, T(0));
            continue;
          }
          const T* xr = xc + int64_t(h) * g.width - g.pad + j;  // xr[ow * s] = x[h][ow*s - p + j]
          std::fill(out, out + lo, T(0));
          if (g.stride == 1) {
            std::copy(xr + lo, xr + hi, out + lo);
          } else if (g.stride == 2) {  // xr[k] is image column k - p + j: the row is xr[p - j, W - 1 + p - j]
            im2col_detail::gather_stride2(xr, g.pad - j, int64_t(g.width) - 1 + g.pad - j, lo, hi, out);
          } else {
            for (int ow = lo; ow < hi; ++ow) out[ow] = xr[ow * g.stride];
          }
          std::fill(out + hi, out + g.out_width, T(0));
        }
      }
}

template <typename T>
void im2col(const ConvGeometry& g, const T* x, T* col, int64_t ld) {
  im2col_rows(g, x, 0, g.out_height, col, ld);
}

template <typename T>
void col2im_add_rows(const ConvGeometry& g, const T* col, int64_t ld, int oh0, int oh1, T* x) {
  if constexpr (std::is_same_v<T, float>) {
    // The stride-2 layers' geometry (3x3, pad 1; the whole lowered row): the kernel columns at once.
    if (g.kernel == 3 && g.stride == 2 && g.pad == 1 && g.out_width == (g.width + 1) / 2) {
      for (int c = 0; c < g.channels; ++c)
        for (int i = 0; i < 3; ++i) {
          const T* rows = col + int64_t(c) * 9 * ld + int64_t(i) * 3 * ld;
          T* xc = x + int64_t(c) * g.height * g.width;
          for (int oh = oh0; oh < oh1; ++oh) {
            const int h = 2 * oh - 1 + i;
            if (h < 0 || h >= g.height) continue;
            const int64_t q = int64_t(oh - oh0) * g.out_width;
            im2col_detail::scatter_add_k3s2p1(rows + q, rows + ld + q, rows + 2 * ld + q, g.out_width, g.width,
                                              xc + int64_t(h) * g.width);
          }
        }
      return;
    }
  }
  for (int c = 0; c < g.channels; ++c)
    for (int i = 0; i < g.kernel; ++i)
      for (int j = 0; j < g.kernel; ++j) {
        const T* row = col + ((int64_t(c) * g.kernel + i) * g.kernel + j) * ld;
        T* xc = x + int64_t(c) * g.height * g.width;
        int lo, hi;
        valid_range(j, g.stride, g.pad, g.width, g.out_width, &lo, &hi);
        for (int oh = oh0; oh < oh1; ++oh) {
          const int h = oh * g.stride - g.pad + i;
          if (h < 0 || h >= g.height) continue;
          const T* in = row + int64_t(oh - oh0) * g.out_width;
          T* xr = xc + int64_t(h) * g.width - g.pad + j;
          if (g.stride == 1) {
            for (int ow = lo; ow < hi; ++ow) xr[ow] += in[ow];
          } else if (g.stride == 2) {
            im2col_detail::scatter_add_stride2(in, g.pad - j, int64_t(g.width) - 1 + g.pad - j, lo, hi, xr);
          } else {
            for (int ow = lo; ow < hi; ++ow) xr[ow * g.stride] += in[ow];
          }
        }
      }
}

template <typename T>
void col2im_add(const ConvGeometry& g, const T* col, int64_t ld, T* x) {
  col2im_add_rows(g, col, ld, 0, g.out_height, x);
}

// Output rows per lowering tile so a (rows(), tile) column block stays within ~512 KiB of cache
// (all rows when the whole lowering fits).
inline int im2col_tile_rows(const ConvGeometry& g) {
  constexpr int64_t kBudgetFloats = 1 << 17;
  const int64_t per_row = g.rows() * g.out_width;
  if (per_row * g.out_height <= kBudgetFloats) return g.out_height;
  return static_cast<int>(std::max<int64_t>(1, kBudgetFloats / per_row));
}

}  // namespace transteleop
