// The im2col + GEMM backend of Conv2d (fp32, or bf16 inputs with fp32 accumulation when
// ctx.bf16): images split across threads, small maps grouped several images per product, large
// lowerings (e.g. the 7x7 output conv on 96x96: 1568 x 9216 per image) done in row tiles that
// stay in cache instead of one lowering per image that streams through memory. Any geometry.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/conv_args.h"
#include "nn/kernels/gemm.h"

namespace transteleop {

// What the forward leaves for the backward.
struct ConvGemmState {
  std::vector<uint16_t> W_bf16;  // bf16 copy of W, made by a bf16 forward (grow-only)
  bool has_bf16 = false;         // W_bf16 holds the forward's W
};

// The pre-rounded W for a GEMM forward: refreshes s->W_bf16 from W when ctx.bf16 (none in fp32).
Bf16Operands gemm_forward_weights(ExecContext& ctx, const Tensor& W, ConvGemmState* s);
// The same for a backward: the forward's copy when it made one, else none (the GEMM rounds W).
Bf16Operands gemm_backward_weights(const ExecContext& ctx, const ConvGemmState* s);
// y[o * ld + p] += b[o] for o < C, p < count: the bias of C channel rows of stride ld.
void add_channel_bias(const Tensor& b, int C, int64_t count, int64_t ld, float* y);
// db[o] += sum_p dy[o * ld + p], p < count, in that order: the bias gradient of C channel rows.
void add_channel_sums(const float* dy, int C, int64_t count, int64_t ld, float* db);

// x: (N, Cin, H, W); y: (N, Cout, OH, OW), sized by the caller.
void conv2d_gemm_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y, ConvGemmState* s);
// s: the forward's state, or null (a bf16 backward then rounds W itself, to the same values).
// Writes dx (skipped when null), adds into G.dW, G.db.
void conv2d_gemm_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                          const ConvGemmState* s, ConvGrads G, Tensor* dx);

}  // namespace transteleop
