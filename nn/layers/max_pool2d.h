// Max pooling, square window k, stride s, no padding (PyTorch's MaxPool2d(k, s), floor mode).
// x: (N, C, H, W), y: (N, C, (H - k)/s + 1, (W - k)/s + 1). The backward routes each output
// gradient to the arg-max input (first one on ties), which forward records.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct MaxPool2dT {
  MaxPool2dT(int kernel_in, int stride_in) : kernel(kernel_in), stride(stride_in) {}
  int kernel, stride;
  struct Cache {
    Shape x_shape;
    std::vector<int32_t> argmax;  // per output: index of the max within its (H, W) plane
  };
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const;
};

using MaxPool2d = MaxPool2dT<float>;

}  // namespace transteleop
