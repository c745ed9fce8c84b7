// The GEMM + col2im backend of ConvTranspose2d (fp32, or bf16 inputs with fp32 accumulation
// when ctx.bf16): col (Cout*k*k, cols) = W^T x, then col2im into y, images grouped as in
// conv2d_gemm.h. Any geometry.
#pragma once

#include "nn/exec_context.h"
#include "nn/kernels/conv2d_gemm.h"
#include "nn/kernels/conv_args.h"

namespace transteleop {

// x: (N, Cin, H, W); y: (N, Cout, OH, OW), sized by the caller. The state is Conv2d's
// (ConvGemmState: the bf16 copy of W).
void conv_transpose2d_gemm_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y,
                                   ConvGemmState* s);
// s: the forward's state, or null (a bf16 backward then rounds W itself, to the same values).
// Writes dx (skipped when null), adds into G.dW, G.db.
void conv_transpose2d_gemm_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy,
                                    const ConvGemmState* s, ConvGrads G, Tensor* dx);

}  // namespace transteleop
