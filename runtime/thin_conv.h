// The engine's convolution for thin layers (fewer than 16 input or output channels: the STN's
// localisation convs and the encoder's stem), which oneDNN's blocked primitives do not take and
// whose im2col + sgemm path allocates in every call. Stride 1, no zero padding (the stem's
// reflection padding is applied before it):
//   y[o][r][c] = b[o] + sum_{ch,i,j} W[o][ch][i][j] x[ch][r + i][c + j]
// x (C, H, W), y (O, H - k + 1, W - k + 1); output channels [o0, o1). Each output row is
// accumulated as a sum of shifted input rows (a vectorised multiply-add over the row).
#pragma once

#include <cstdint>

namespace transteleop {

void thin_conv_forward(const float* x, int channels, int height, int width, const float* W,
                       const float* bias, int kernel, int64_t o0, int64_t o1, float* y);

}  // namespace transteleop
