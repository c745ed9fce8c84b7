// The reference convolution: the definition as direct loops (nn/layers/conv2d.h), in any
// precision. The fast backends are tested against it, and it is the double path.
//   y[n][o][oh][ow] = b[o] + sum_{c,i,j} W[o][c][i][j] * x[n][c][oh*s - p + i][ow*s - p + j]
// x: (N, Cin, H, W), y: (N, Cout, OH, OW), already sized by the caller.
#pragma once

#include "nn/kernels/conv_args.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
void conv2d_reference_forward(const ConvParamsT<T>& L, const TensorT<T>& x, TensorT<T>* y);

// dy: (N, Cout, OH, OW). Writes dx (skipped when null), adds into G.dW, G.db.
template <typename T>
void conv2d_reference_backward(const ConvParamsT<T>& L, const TensorT<T>& x, const TensorT<T>& dy,
                               ConvGradsT<T> G, TensorT<T>* dx);

}  // namespace transteleop
