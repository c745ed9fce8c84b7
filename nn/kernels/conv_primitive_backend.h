// The oneDNN primitive backend of Conv2d and ConvTranspose2d (conv_primitive.h holds the
// primitives; the layer's shape, ConvPrimitiveShape::transposed, decides which kind they are):
// each thread runs its chunk of images (Winograd layers: one whole-batch call on an OpenMP team,
// below), the bias is added per output channel, and the weight (and bias) gradients are reduced
// over the threads in thread order (weight_grad_reduce.h), so results are deterministic.
// The state the forward leaves for the backward is ConvPrimitiveWeights: W in the primitives'
// layouts.
#pragma once

#include <cstdint>

#include "nn/exec_context.h"
#include "nn/kernels/conv_args.h"
#include "nn/kernels/conv_primitive.h"

namespace transteleop {

// Winograd layers run as one whole-batch oneDNN call on an OpenMP team of the pool's size instead
// of one call per thread on its share of the batch: faster on the residual convs, because the
// team shares the weight transforms that every batch-split thread would redo. The pool's own
// threads sleep meanwhile. The direct kernels are slower this way over the whole compact step
// (docs/performance.md), so they keep the batch split. Returns the whole-batch shape in *w when
// this applies.
bool whole_batch_call(ExecContext& ctx, const ConvPrimitiveShape& s, ConvPrimitiveShape* w);

// Whether a primitive layer's backward runs on the primitives (see ExecContext::conv_backward).
bool backward_on_primitives(const ExecContext& ctx, const ConvPrimitiveShape& s);

// y (n, Cout, hw) += b per output channel, split over the (image, channel) rows.
void add_bias(ExecContext& ctx, const ConvParams& L, int64_t n, int64_t hw, float* y);
// The adjoint of add_bias: db[o] += the sum of dy's (n, o) rows of hw values, split over the
// channels (each channel's sum in image order, whatever the thread count).
void add_bias_grad(ExecContext& ctx, const ConvParams& L, int64_t n, int64_t hw, const float* dy, Tensor* db);

// s: the layer's shape for the whole batch (conv_primitive_usable(s, threads) must hold).
// x: (N, Cin, H, W); y: (N, Cout, OH, OW), sized by the caller; *w receives W in the primitives'
// layouts (the backward-data copy only if backward_on_primitives).
void conv_primitive_layer_forward(ExecContext& ctx, const ConvParams& L, const ConvPrimitiveShape& s,
                                  const Tensor& x, Tensor* y, ConvPrimitiveWeights* w);
// w: the forward's. Writes dx (skipped when null), adds into G.dW, G.db.
void conv_primitive_layer_backward(ExecContext& ctx, const ConvParams& L, const ConvPrimitiveShape& s,
                                   const Tensor& x, const Tensor& dy, const ConvPrimitiveWeights& w, ConvGrads G,
                                   Tensor* dx);

}  // namespace transteleop
