// The STN's sampling grid (PyTorch's affine_grid, align_corners = false): for an output of
// H x W pixels, pixel (i, j) has normalised coordinates u = (2j + 1)/W - 1, v = (2i + 1)/H - 1
// in [-1, 1], and samples the input at
//   grid[n][i][j] = theta[n] (2x3, row-major) * (u, v, 1).
// theta: (N, 6), grid: (N, H, W, 2) holding (x, y) in the same normalised coordinates.
#pragma once

#include "nn/exec_context.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct AffineGridT {
  AffineGridT(int height_in, int width_in) : height(height_in), width(width_in) {}
  int height, width;
  void forward(ExecContext& ctx, const TensorT<T>& theta, TensorT<T>* grid) const;
  // dtheta[n] = sum_{i,j} dgrid[n][i][j] (u, v, 1)^T (written, not accumulated).
  void backward(ExecContext& ctx, const TensorT<T>& dgrid, TensorT<T>* dtheta) const;
};

using AffineGrid = AffineGridT<float>;

}  // namespace transteleop
