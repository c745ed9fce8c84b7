// The im2col + GEMM backend of Conv2d (fp32, or bf16 inputs with fp32 accumulation when
// ctx.bf16): images split across threads, small maps grouped several images per product, large
// lowerings (e.g. the 7x7 output conv on 96x96: 1568 x 9216 per image) done in row tiles that
// stay in cache instead of one lowering per image that streams through memory. Any geometry.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/conv_args.h"

namespace transteleop {

// What the forward leaves for the backward.
struct ConvGemmState {
  std::vector<uint16_t> W_bf16;  // bf16 copy of W, made by a bf16 forward (grow-only)
  bool has_bf16 = false;         // W_bf16 holds the forward's W
};

// x: (N, Cin, H, W); y: (N, Cout, OH, OW), sized by the caller.
void conv2d_gemm_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y, ConvGemmState* s);
// s: the forward's state, or null (a bf16 backward then rounds W itself, to the same values).
// Writes dx (skipped when null), adds into G.dW, G.db.
void conv2d_gemm_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                          const ConvGemmState* s, ConvGrads G, Tensor* dx);

}  // namespace transteleop
