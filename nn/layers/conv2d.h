// 2-D convolution (cross-correlation, as in PyTorch), square kernel, zero padding.
//   y[n][o][oh][ow] = b[o] + sum_{c,i,j} W[o][c][i][j] * x[n][c][oh*s - p + i][ow*s - p + j]
// x: (N, Cin, H, W), y: (N, Cout, OH, OW), OH = (H + 2p - k) / s + 1.
// The layer is the contract and the choice of backend (nn/kernels/): double runs the reference
// loops; float with ctx.fast takes, in order, our Winograd (3x3 stride 1, >= 16 channels, asked
// for, oneDNN without Winograd kernels), oneDNN's primitives (>= 16 channels on both sides),
// the direct loops (thin stride-1 unpadded outputs), else im2col + GEMM. The backward runs on
// the forward's backend (a primitive forward's on im2col + GEMM where backward_on_primitives
// says so).
#pragma once

#include <cstdint>
#include <variant>
#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/conv2d_gemm.h"
#include "nn/kernels/conv2d_winograd.h"
#include "nn/kernels/conv_args.h"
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

  // What the forward leaves for the backward: its input, the backend it ran on and that
  // backend's state (none for the reference and direct loops).
  struct Cache {
    const TensorT<T>* x = nullptr;  // the forward input, kept alive by the caller
    ConvBackend backend = ConvBackend::kReference;
    std::variant<std::monostate, ConvGemmState, ConvPrimitiveWeights, ConvWinogradState> state;
  };

  Shape output_shape(const Shape& x) const;
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  // Writes dx (skipped when dx is null, e.g. for the first layer), adds into dW, db.
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();
  // The view of W, b and the geometry that the backends (nn/kernels/conv2d_*.h) take.
  ConvParamsT<T> args() const { return {in_channels, out_channels, kernel, stride, padding, has_bias, W, b}; }
  ConvGradsT<T> grads() { return {dW, db}; }
};

using Conv2d = Conv2dT<float>;

// Whether L's fast path runs on our Winograd F(2x2, 3x3) / F(3x3, 3x3) kernels
// (nn/kernels/winograd.h): fp32 3x3 stride-1 convs with >= 16 channels on both sides,
// Winograd asked for, and no oneDNN Winograd kernels on this CPU.
bool conv2d_uses_our_winograd(const ExecContext& ctx, const Conv2d& L);

}  // namespace transteleop
