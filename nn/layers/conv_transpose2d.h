// 2-D transposed convolution (PyTorch's ConvTranspose2d): the adjoint of a stride-s convolution,
// each input pixel scattering a weighted kernel into the output.
//   y[n][o][ih*s - p + i][iw*s - p + j] += x[n][c][ih][iw] * W[c][o][i][j]   (+ b[o])
// x: (N, Cin, H, W), y: (N, Cout, OH, OW), OH = (H - 1) s - 2p + k + output_padding.
// The layer is the contract and the choice of backend (nn/kernels/): double runs the reference
// loops; float with ctx.fast oneDNN's primitives (>= 16 channels on both sides), else GEMM +
// col2im. The backward runs on the forward's backend (a primitive forward's on GEMM + col2im
// where backward_on_primitives says so).
#pragma once

#include <cstdint>
#include <variant>
#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/conv2d_gemm.h"
#include "nn/kernels/conv_args.h"
#include "nn/kernels/conv_primitive.h"
#include "nn/param.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct ConvTranspose2dT {
  ConvTranspose2dT(int in_channels, int out_channels, int kernel, int stride, int padding,
                   int output_padding, bool bias);

  int in_channels, out_channels, kernel, stride, padding, output_padding;
  bool has_bias;
  TensorT<T> W, b;    // params: (Cin, Cout, k, k) (PyTorch's layout), (Cout)
  TensorT<T> dW, db;  // grads, same shapes, empty until the first backward (nn/param.h),
                      // which accumulates into them (+=)

  // What the forward leaves for the backward: its input, the backend it ran on and that
  // backend's state (none for the reference loops).
  struct Cache {
    const TensorT<T>* x = nullptr;
    ConvBackend backend = ConvBackend::kReference;
    std::variant<std::monostate, ConvGemmState, ConvPrimitiveWeights> state;
  };

  Shape output_shape(const Shape& x) const;
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();
  // The view of W, b and the geometry that the backends (nn/kernels/conv_transpose2d_*.h) take.
  ConvParamsT<T> args() const { return {in_channels, out_channels, kernel, stride, padding, has_bias, W, b}; }
  ConvGradsT<T> grads() { return {dW, db}; }
};

using ConvTranspose2d = ConvTranspose2dT<float>;

}  // namespace transteleop
