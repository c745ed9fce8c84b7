// The reference transposed convolution: the definition as direct loops
// (nn/layers/conv_transpose2d.h), in any precision; the fast backends are tested against it.
//   y[n][o][ih*s - p + i][iw*s - p + j] += x[n][c][ih][iw] * W[c][o][i][j]   (+ b[o])
// x: (N, Cin, H, W), y: (N, Cout, OH, OW), already sized by the caller; W (Cin, Cout, k, k).
#pragma once

#include "nn/kernels/conv_args.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
void conv_transpose2d_reference_forward(const ConvParamsT<T>& L, const TensorT<T>& x, TensorT<T>* y);

// Writes dx (skipped when null), adds into G.dW, G.db.
template <typename T>
void conv_transpose2d_reference_backward(const ConvParamsT<T>& L, const TensorT<T>& x, const TensorT<T>& dy,
                                         ConvGradsT<T> G, TensorT<T>* dx);

}  // namespace transteleop
