// Moving a group of g images between NCHW layout and the channel-major matrix (C, g*HW) that a
// single matrix product over several images wants (small feature maps, e.g. 6x6, make a poor
// GEMM one image at a time).
#pragma once

#include <algorithm>
#include <cstdint>

namespace transteleop {

// dst[c][k*hw + p] = src[(n0+k)][c][p] for k < g.  src: (N, C, hw).  dst: (C, g*hw).
template <typename T>
void gather_images(const T* src, int n0, int g, int channels, int64_t hw, T* dst) {
  for (int k = 0; k < g; ++k)
    for (int c = 0; c < channels; ++c) {
      const T* s = src + ((int64_t(n0) + k) * channels + c) * hw;
      std::copy(s, s + hw, dst + c * g * hw + k * hw);
    }
}

// Inverse of gather_images.
template <typename T>
void scatter_images(const T* src, int n0, int g, int channels, int64_t hw, T* dst) {
  for (int k = 0; k < g; ++k)
    for (int c = 0; c < channels; ++c) {
      const T* s = src + c * g * hw + k * hw;
      std::copy(s, s + hw, dst + ((int64_t(n0) + k) * channels + c) * hw);
    }
}

// How many images to multiply at once so a product has at least ~256 columns.
inline int image_group_size(int64_t hw, int64_t images) {
  const int64_t g = (256 + hw - 1) / hw;
  return static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(g, images)));
}

}  // namespace transteleop
