// 2-D convolution (cross-correlation, as in PyTorch), square kernel, zero padding.
//   y[n][o][oh][ow] = b[o] + sum_{c,i,j} W[o][c][i][j] * x[n][c][oh*s - p + i][ow*s - p + j]
// x: (N, Cin, H, W), y: (N, Cout, OH, OW), OH = (H + 2p - k) / s + 1.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/conv_primitive.h"
#include "nn/param.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct Conv2dT {
  Conv2dT(int in_channels, int out_channels, int kernel, int stride, int padding, bool bias);

  int in_channels, out_channels, kernel, stride, padding;
  bool has_bias;
  TensorT<T> W, b;    // params: (Cout, Cin, k, k), (Cout) (empty without bias)
  TensorT<T> dW, db;  // grads, same shapes, empty until the first backward (nn/param.h),
                      // which accumulates into them (+=)

  struct Cache {
    const TensorT<T>* x = nullptr;  // the forward input, kept alive by the caller
    std::vector<uint16_t> W_bf16;  // bf16 copy of W, made by forward on the bf16 GEMM path
    ConvPrimitiveWeights W_prim;   // W in the oneDNN primitives' layouts (primitive path)
    std::vector<float> W_wino;     // W transformed for our Winograd path, (P, O, C)
    int W_wino_tile = 0;           // its output tile m (2 or 3), set by the forward
    std::vector<float> V_wino;     // the forward's transformed input tiles, (P, T, C), for the backward
  };

  Shape output_shape(const Shape& x) const;
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  // Writes dx (skipped when dx is null, e.g. for the first layer), adds into dW, db.
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();
};

using Conv2d = Conv2dT<float>;

// Whether L's fast path runs on our Winograd F(2x2, 3x3) / F(3x3, 3x3) kernels
// (nn/kernels/winograd.h): fp32 3x3 stride-1 convs with >= 16 channels on both sides,
// Winograd asked for, and no oneDNN Winograd kernels on this CPU.
bool conv2d_uses_our_winograd(const ExecContext& ctx, const Conv2d& L);

}  // namespace transteleop
