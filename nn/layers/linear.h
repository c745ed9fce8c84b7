// Fully connected layer. y = x W^T + b.  x: (N, in), y: (N, out).
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
#include "nn/param.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct LinearT {
  LinearT(int in_features, int out_features, bool bias = true);

  int in_features, out_features;
  bool has_bias;
  TensorT<T> W, b;    // params: (out, in), (out)
  TensorT<T> dW, db;  // grads, same shapes, empty until the first backward (nn/param.h),
                      // which accumulates into them (+=)

  struct Cache {
    const TensorT<T>* x = nullptr;
    std::vector<uint16_t> W_bf16;  // bf16 copy of W, made by forward on the bf16 fast path
  };

  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const;
  // Writes dx (skipped when null), adds into dW, db.
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx);
  std::vector<ParamRefT<T>> params();
};

using Linear = LinearT<float>;

}  // namespace transteleop
