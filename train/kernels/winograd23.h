// Winograd F(2x2, 3x3) convolution (3x3 kernel, stride 1, zero padding), fp32, for CPUs where
// oneDNN 2.6 has no Winograd kernels (it has them for AVX-512 only). Each 2x2 output tile costs
// 16 products per channel pair instead of 36: the products are 16 matrix multiplications (one
// per transform coordinate xi) of the transformed weights U_xi (O, C) with the transformed input
// tiles V_xi (C, T), T = images x tiles, on the fp32 sgemm.
//   U = G g G^T (4x4 per (o, c)),  V = B^T d B (4x4 per (c, tile)),  Y = A^T (U . V summed over c) A
// The backward passes are the exact adjoints of these steps:
//   dM = A dY A^T,  dV_xi = U_xi^T dM_xi -> dx += B dV B^T,  dU_xi = dM_xi V_xi^T -> dW = G^T dU G.
// Rounding differs from a direct sum by a few ulps of the output scale (the transforms hold only
// +-1 and 1/2). One thread's chunk of images per call; per-thread grow-only buffers, so steady
// state calls do not allocate.
#pragma once

#include <cstdint>

namespace transteleop {

struct Winograd23Geometry {
  int channels = 0, height = 0, width = 0;  // input image (C, H, W)
  int out_channels = 0, pad = 0;
  int out_height() const { return height + 2 * pad - 2; }
  int out_width() const { return width + 2 * pad - 2; }
  int tiles_h() const { return (out_height() + 1) / 2; }
  int tiles_w() const { return (out_width() + 1) / 2; }
  int64_t weights_size() const { return int64_t(16) * out_channels * channels; }  // U and dU each
};

// U (16, O, C) from W (O, C, 3, 3), output channels [o0, o1) (split the call across threads).
// The forward multiplies by U_xi^T as a transposed-B product, which oneDNN's sgemm runs as fast
// as the plain one on these shapes (one thread: 71-82 GFLOP/s, plain 57-80; a transposed A is
// the slow case, 43-57), so no transposed copy is kept.
void winograd23_transform_weights(const Winograd23Geometry& g, const float* W, float* U, int o0, int o1);

// y (n, O, OH, OW) = conv(x (n, C, H, W)) without bias, overwritten. U as transformed above.
void winograd23_forward(const Winograd23Geometry& g, int n, const float* x, const float* U, float* y);

// For n images: dU (16, O, C) = this chunk's gradient of U (overwritten), and unless dx is null,
// dx (n, C, H, W) = the gradient of x (overwritten).
void winograd23_backward(const Winograd23Geometry& g, int n, const float* x, const float* dy, const float* U,
                         float* dU, float* dx);

// dW (O, C, 3, 3) += G^T dU G, dU = the sum of the parts (dU of each chunk, added in the order
// given, so the result does not depend on timing), output channels [o0, o1).
void winograd23_weight_grad(const Winograd23Geometry& g, const float* const* parts, int num_parts, float* dW,
                            int o0, int o1);

}  // namespace transteleop
