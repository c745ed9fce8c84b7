// Mean squared error, L = (1/M) sum_i (pred_i - target_i)^2 over all M values
// (L_joint: pred and target are (N, 22) joint angles in rad). Writes dL/dpred when not null.
#pragma once

#include "nn/tensor.h"

namespace transteleop {

template <typename T>
T mse_loss(const TensorT<T>& pred, const TensorT<T>& target, TensorT<T>* dpred) {
  TT_CHECK(pred.shape() == target.shape(), "mse loss: pred ", pred.shape(), " target ",
           target.shape(), " must match");
  const int64_t M = pred.size();
  if (dpred) dpred->resize(pred.shape());
  double sum = 0;
  for (int64_t i = 0; i < M; ++i) {
    const double r = double(pred[i]) - double(target[i]);
    sum += r * r;
    if (dpred) (*dpred)[i] = T(2 * r / M);
  }
  return T(sum / M);
}

}  // namespace transteleop
