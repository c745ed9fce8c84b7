// Our Winograd backend of Conv2d (the transforms and products of nn/kernels/winograd.h): fp32
// 3x3 stride-1 convs, F(2x2, 3x3) or F(3x3, 3x3), run as phases over the pool: the weights
// transformed (split over output channels), the input tiles (over images) into V, kept in the
// state for the backward, the products (over coordinates) into the shared M, the outputs (over
// images). The layer takes it for >= 16 channels on both sides where oneDNN has no Winograd
// kernels (below AVX-512); any channel counts work.
#pragma once

#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/conv_args.h"

namespace transteleop {

// What the forward leaves for the backward (grow-only).
struct ConvWinogradState {
  std::vector<float> W;  // W transformed, U (P, O, C)
  int tile = 0;          // its output tile m (2 or 3); 0 = no forward yet
  std::vector<float> V;  // the forward's transformed input tiles, (P, T, C)
};

// Whether L can run on it (3x3, stride 1).
bool conv2d_winograd_supports(const ConvParams& L);

// tile: 2 or 3, or 0 = winograd_tile_for's choice for the map. y sized by the caller.
void conv2d_winograd_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y, int tile,
                             ConvWinogradState* s);
// s: the forward's (its tile and tiles). Writes dx (skipped when null), adds into G.dW, G.db.
void conv2d_winograd_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                              const ConvWinogradState& s, ConvGrads G, Tensor* dx);

}  // namespace transteleop
