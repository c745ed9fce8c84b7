// The direct backend of Conv2d: the SIMD loops of nn/kernels/direct_conv.h over the batch, images
// split across threads. For stride-1 unpadded layers with a thin output (fewer than 16 output
// channels, at most as many as input channels: the decoder's 32 -> 1 output conv), where it is
// faster than im2col + GEMM; on the 1 -> 32 first conv the GEMM path is faster, so thin inputs
// stay there. bf16 does not apply: these are not matrix products. No state.
#pragma once

#include "nn/exec_context.h"
#include "nn/kernels/conv_args.h"

namespace transteleop {

// Whether this build has the direct loops (AVX-512, or AVX2 + FMA).
bool conv2d_direct_available();
// Whether L can run on them (a build with them, stride 1, no padding); any channel counts.
bool conv2d_direct_supports(const ConvParams& L);
// Whether the layer takes them by default: supported and a thin output, as above.
bool conv2d_direct_preferred(const ConvParams& L);

// x: (N, Cin, H, W); y: (N, Cout, OH, OW), sized by the caller. Requires conv2d_direct_supports.
void conv2d_direct_forward(ExecContext& ctx, const ConvParams& L, const Tensor& x, Tensor* y);
// Writes dx (skipped when null), adds into G.dW, G.db.
void conv2d_direct_backward(ExecContext& ctx, const ConvParams& L, const Tensor& x, const Tensor& dy, ConvGrads G,
                            Tensor* dx);

}  // namespace transteleop
