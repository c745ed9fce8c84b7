// Shape-only and combining operations between layers, each with its backward:
// reshape (Flatten / Reshape), residual add, channel concatenation.
#pragma once

#include <algorithm>

#include "nn/exec_context.h"
#include "nn/tensor.h"

namespace transteleop {

// y = x viewed as `shape` (same number of values); the backward is the reverse reshape.
template <typename T>
void reshape_forward(const TensorT<T>& x, const Shape& shape, TensorT<T>* y) {
  TT_CHECK(shape.numel() == x.size(), "reshape ", x.shape(), " -> ", shape, " changes the size");
  y->resize(shape);
  std::copy(x.data(), x.data() + x.size(), y->data());
}
// Flatten (N, ...) -> (N, prod(...)).
template <typename T>
void flatten_forward(const TensorT<T>& x, TensorT<T>* y) {
  reshape_forward(x, Shape{x.dim(0), int(x.size() / x.dim(0))}, y);
}

// y = a + b (residual connection); the backward passes dy to both branches unchanged.
template <typename T>
void add_forward(ExecContext& ctx, const TensorT<T>& a, const TensorT<T>& b, TensorT<T>* y) {
  TT_CHECK(a.shape() == b.shape(), "add: shapes ", a.shape(), " and ", b.shape(), " differ");
  y->resize(a.shape());
  ctx.pool->parallel_for(a.size(), [&](int64_t s, int64_t e, int) {
    for (int64_t i = s; i < e; ++i) (*y)[i] = a[i] + b[i];
  }, 16384);
}
// acc += g (gradient of a value used twice, e.g. the identity branch of a residual block).
template <typename T>
void accumulate(ExecContext& ctx, const TensorT<T>& g, TensorT<T>* acc) {
  TT_CHECK(g.shape() == acc->shape(), "accumulate: shapes ", g.shape(), " and ", acc->shape());
  ctx.pool->parallel_for(g.size(), [&](int64_t s, int64_t e, int) {
    for (int64_t i = s; i < e; ++i) (*acc)[i] += g[i];
  }, 16384);
}

// y = concat(a, b) along dim 1: (N, Ca, ...) and (N, Cb, ...) -> (N, Ca + Cb, ...).
template <typename T>
void concat_forward(const TensorT<T>& a, const TensorT<T>& b, TensorT<T>* y) {
  Shape s = a.shape();
  TT_CHECK(a.rank() == b.rank() && a.dim(0) == b.dim(0), "concat: ", a.shape(), " and ", b.shape());
  for (int i = 2; i < a.rank(); ++i)
    TT_CHECK(a.dim(i) == b.dim(i), "concat: ", a.shape(), " and ", b.shape(), " differ in dim ", i);
  s.dims[1] = a.dim(1) + b.dim(1);
  y->resize(s);
  const int64_t ia = a.size() / a.dim(0), ib = b.size() / b.dim(0);
  for (int n = 0; n < a.dim(0); ++n) {
    std::copy(a.data() + n * ia, a.data() + (n + 1) * ia, y->data() + n * (ia + ib));
    std::copy(b.data() + n * ib, b.data() + (n + 1) * ib, y->data() + n * (ia + ib) + ia);
  }
}
// Splits dy back into the parts of a (Ca channels) and b.
template <typename T>
void concat_backward(const TensorT<T>& dy, const Shape& a_shape, const Shape& b_shape,
                     TensorT<T>* da, TensorT<T>* db) {
  da->resize(a_shape);
  db->resize(b_shape);
  const int64_t ia = da->size() / a_shape[0], ib = db->size() / b_shape[0];
  TT_CHECK(dy.size() == da->size() + db->size(), "concat backward: dy ", dy.shape());
  for (int n = 0; n < a_shape[0]; ++n) {
    std::copy(dy.data() + n * (ia + ib), dy.data() + n * (ia + ib) + ia, da->data() + n * ia);
    std::copy(dy.data() + n * (ia + ib) + ia, dy.data() + (n + 1) * (ia + ib), db->data() + n * ib);
  }
}

}  // namespace transteleop
