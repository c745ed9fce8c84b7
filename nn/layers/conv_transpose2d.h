// 2-D transposed convolution (PyTorch's ConvTranspose2d): the adjoint of a stride-s convolution,
// each input pixel scattering a weighted kernel into the output.
//   y[n][o][ih*s - p + i][iw*s - p + j] += x[n][c][ih][iw] * W[c][o][i][j]   (+ b[o])
// x: (N, Cin, H, W), y: (N, Cout, OH, OW), OH = (H - 1) s - 2p + k + output_padding.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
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

  struct Cache {
    const TensorT<T>* x = nullptr;
    std::vector<uint16_t> W_bf16;  // bf16 copy of W, made by forward on the bf16 GEMM path
    ConvPrimitiveWeights W_prim;   // W in the oneDNN primitives' layouts (primitive path)
  };

  Shape output_shape(const Shape& x) const;
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();
};

using ConvTranspose2d = ConvTranspose2dT<float>;

}  // namespace transteleop
