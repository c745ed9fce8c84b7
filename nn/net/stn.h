// The spatial transformer (docs/paper_facts.md §1, before the encoder): a localisation network
//   Conv7 1->8, MaxPool2, ReLU, Conv5 8->10, MaxPool2, ReLU, flatten (10x20x20 for 96 input),
//   FC ->256 ReLU, FC ->32 ReLU, FC ->6 = theta (2x3 affine, row-major)
// then an affine grid and bilinear sampling of the input at the grid (same size as the input).
// x: (N, 1, S, S), y: (N, 1, S, S). The input image needs no gradient (it is data), so the
// backward only trains the localisation network, through theta.
#pragma once

#include <vector>

#include "nn/exec_context.h"
#include "nn/layers/affine_grid.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/grid_sample.h"
#include "nn/layers/linear.h"
#include "nn/layers/max_pool2d.h"
#include "nn/net/blocks.h"
#include "nn/param.h"

namespace transteleop {

struct Stn {
  explicit Stn(int image_size);
  const Tensor& forward(ExecContext& ctx, const Tensor& x);
  void backward(ExecContext& ctx, const Tensor& dy);
  std::vector<ParamRef> params();
  std::vector<ParamRef> buffers() { return {}; }  // none (no batch norm)
  const Tensor& theta() const { return theta_; }  // (N, 6)
  const Tensor& output() const { return out_; }   // the warped input of the last forward
  // The usual start (the release does not do it): last FC weights 0, bias = identity.
  void init_identity();

  int image_size;
  Conv2d loc1, loc2;
  MaxPool2d pool{2, 2};
  LinearBlock fc1, fc2, fc3;
  AffineGrid grid;
  GridSample sampler;

 private:
  Tensor c1_, p1_, c2_, p2_, flat_, grid_, out_;
  Tensor g_theta_, g_grid_, g_h2_, g_h1_, g_flat_, g_p2_, g_c2_, g_p1_, g_c1_;
  Conv2d::Cache loc1_cache_, loc2_cache_;
  MaxPool2d::Cache pool1_cache_, pool2_cache_;
  GridSample::Cache sampler_cache_;
  Tensor theta_;
};

}  // namespace transteleop
