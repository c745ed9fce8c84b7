// Binary cross-entropy on logits (the GAN loss), mean over all M values, target in [0, 1]:
//   l(x, t) = max(x, 0) - x t + log(1 + exp(-|x|))       (= -t log s(x) - (1-t) log(1 - s(x)))
//   dl/dx = sigmoid(x) - t.
// The max/abs form never overflows. Writes dL/dlogits when not null.
#pragma once

#include <algorithm>
#include <cmath>

#include "nn/tensor.h"

namespace transteleop {

template <typename T>
T bce_with_logits_loss(const TensorT<T>& logits, const TensorT<T>& target, TensorT<T>* dlogits) {
  TT_CHECK(logits.shape() == target.shape(), "bce loss: logits ", logits.shape(), " target ",
           target.shape(), " must match");
  const int64_t M = logits.size();
  if (dlogits) dlogits->resize(logits.shape());
  double sum = 0;
  for (int64_t i = 0; i < M; ++i) {
    const double x = logits[i], t = target[i];
    sum += std::max(x, 0.0) - x * t + std::log1p(std::exp(-std::abs(x)));
    if (dlogits) (*dlogits)[i] = T((1 / (1 + std::exp(-x)) - t) / M);
  }
  return T(sum / M);
}

}  // namespace transteleop
