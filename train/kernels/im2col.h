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
