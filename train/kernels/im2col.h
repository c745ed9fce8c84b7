// Lowering a convolution to a matrix product. For one image x (C, H, W), a kernel (kh, kw),
// stride s and zero padding p, column matrix row r = (c, i, j) and column q = (oh, ow) hold
//   col[r][q] = x[c][oh*s - p + i][ow*s - p + j]   (0 outside the image),
// so conv(x) = W (Cout, C*kh*kw) * col. col has row stride ld (images can sit side by side).
// col2im is the adjoint: it adds every col entry back to the pixel it came from.
#pragma once

#include <cstdint>

namespace transteleop {

struct ConvGeometry {
  int channels, height, width;  // input image (C, H, W)
  int kernel, stride, pad;
  int out_height, out_width;
  int64_t rows() const { return int64_t(channels) * kernel * kernel; }
  int64_t cols() const { return int64_t(out_height) * out_width; }
};

template <typename T>
void im2col(const ConvGeometry& g, const T* x, T* col, int64_t ld) {
  for (int c = 0; c < g.channels; ++c)
    for (int i = 0; i < g.kernel; ++i)
      for (int j = 0; j < g.kernel; ++j) {
        T* row = col + ((int64_t(c) * g.kernel + i) * g.kernel + j) * ld;
        const T* xc = x + int64_t(c) * g.height * g.width;
        for (int oh = 0; oh < g.out_height; ++oh) {
          const int h = oh * g.stride - g.pad + i;
          T* out = row + int64_t(oh) * g.out_width;
          if (h < 0 || h >= g.height) {
            for (int ow = 0; ow < g.out_width; ++ow) out[ow] = T(0);
            continue;
          }
          const T* xr = xc + int64_t(h) * g.width;
          if (g.stride == 1) {
            const int w0 = j - g.pad;
            for (int ow = 0; ow < g.out_width; ++ow) {
              const int w = w0 + ow;
              out[ow] = (w >= 0 && w < g.width) ? xr[w] : T(0);
            }
          } else {
            for (int ow = 0; ow < g.out_width; ++ow) {
              const int w = ow * g.stride - g.pad + j;
              out[ow] = (w >= 0 && w < g.width) ? xr[w] : T(0);
            }
          }
        }
      }
}

template <typename T>
void col2im_add(const ConvGeometry& g, const T* col, int64_t ld, T* x) {
  for (int c = 0; c < g.channels; ++c)
    for (int i = 0; i < g.kernel; ++i)
      for (int j = 0; j < g.kernel; ++j) {
        const T* row = col + ((int64_t(c) * g.kernel + i) * g.kernel + j) * ld;
        T* xc = x + int64_t(c) * g.height * g.width;
        for (int oh = 0; oh < g.out_height; ++oh) {
          const int h = oh * g.stride - g.pad + i;
          if (h < 0 || h >= g.height) continue;
          const T* in = row + int64_t(oh) * g.out_width;
          T* xr = xc + int64_t(h) * g.width;
          for (int ow = 0; ow < g.out_width; ++ow) {
            const int w = ow * g.stride - g.pad + j;
            if (w >= 0 && w < g.width) xr[w] += in[ow];
          }
        }
      }
}

}  // namespace transteleop
