// Bilinear sampling of an image at a grid of normalised points (PyTorch's grid_sample,
// mode bilinear, padding zeros, align_corners = false). A grid point (x, y) in [-1, 1] maps to the
// pixel coordinate ix = ((x + 1) W - 1) / 2 (iy likewise); the output is the bilinear blend of
// the 4 pixels around it, pixels outside the image counting as 0.
// image: (N, C, H, W), grid: (N, OH, OW, 2), y: (N, C, OH, OW).
// Backward gives both the image gradient (scattered with the bilinear weights) and the grid
// gradient (d blend / d ix scaled by W/2), so the STN's theta is trained through it.
#pragma once

#include "nn/exec_context.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct GridSampleT {
  struct Cache {
    const TensorT<T>* image = nullptr;
    const TensorT<T>* grid = nullptr;
  };
  void forward(ExecContext& ctx, const TensorT<T>& image, const TensorT<T>& grid, TensorT<T>* y,
               Cache* c) const;
  // Writes dimage (skipped when null) and dgrid.
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dimage,
                TensorT<T>* dgrid) const;
};

using GridSample = GridSampleT<float>;

}  // namespace transteleop
