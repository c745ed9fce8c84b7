// Reflection padding by p on each side (PyTorch's ReflectionPad2d): index -1 maps to 1,
// H maps to H - 2 (the edge pixel is not repeated). x: (N, C, H, W), y: (N, C, H+2p, W+2p).
// The backward adds each output gradient to the input pixel it was read from.
#pragma once

#include "nn/exec_context.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct ReflectionPad2dT {
  explicit ReflectionPad2dT(int pad_in) : pad(pad_in) {}
  int pad;
  struct Cache {
    Shape x_shape;
  };
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const;
};

using ReflectionPad2d = ReflectionPad2dT<float>;

}  // namespace transteleop
