// TeachNet's joint-limit penalty: a hinge outside each joint's range, summed over the joints
// and averaged over the batch:
//   L = (1/N) sum_n sum_j max(0, lower_j - q_nj) + max(0, q_nj - upper_j)
// q: (N, J) joint angles in rad; lower_rad, upper_rad: (J). Writes dL/dq when not null
// (0 inside the limits, -1/N below, +1/N above).
#pragma once

#include "nn/tensor.h"

namespace transteleop {

template <typename T>
T joint_limit_loss(const TensorT<T>& q, const TensorT<T>& lower_rad, const TensorT<T>& upper_rad,
                   TensorT<T>* dq) {
  TT_CHECK(q.rank() == 2 && lower_rad.size() == q.dim(1) && upper_rad.size() == q.dim(1),
           "joint limit loss: q ", q.shape(), " lower ", lower_rad.shape(), " upper ",
           upper_rad.shape(), " expected (N, J), (J), (J)");
  const int N = q.dim(0), J = q.dim(1);
  if (dq) dq->resize(q.shape());
  double sum = 0;
  for (int n = 0; n < N; ++n)
    for (int j = 0; j < J; ++j) {
      const double v = q[int64_t(n) * J + j], lo = lower_rad[j], hi = upper_rad[j];
      double g = 0;
      if (v < lo) {
        sum += lo - v;
        g = -1.0 / N;
      } else if (v > hi) {
        sum += v - hi;
        g = 1.0 / N;
      }
      if (dq) (*dq)[int64_t(n) * J + j] = T(g);
    }
  return T(sum / N);
}

}  // namespace transteleop
