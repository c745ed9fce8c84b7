#include "nn/layers/tensor_ops.h"

#include <gtest/gtest.h>

#include <vector>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::TensorD;

// loss = sum(concat(a, b) * r): the backward split must route r's parts to a and b.
TEST(TensorOpsTest, ConcatGradients) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(81);
  const Shape a_shape{2, 3, 2, 2}, b_shape{2, 1, 2, 2};
  testing::LayerCase<double> lc;
  lc.name = "concat";
  lc.inputs = {{"a", a_shape}, {"b", b_shape}};
  lc.forward = [](ExecContext&, const std::vector<TensorD>& x, std::vector<TensorD>* y) {
    y->resize(1);
    concat_forward(x[0], x[1], &(*y)[0]);
  };
  lc.backward = [&](ExecContext&, const std::vector<TensorD>& dy, std::vector<TensorD>* dx) {
    concat_backward(dy[0], a_shape, b_shape, &(*dx)[0], &(*dx)[1]);
  };
  testing::check_layer_gradients(lc, ctx, &rng);
}

// Outputs a + b and flatten(a), so loss = sum((a + b) * r) + sum(flatten(a) * s): a is used
// twice, its gradient accumulates (the reshape of s added to r).
TEST(TensorOpsTest, AddReshapeAndAccumulateGradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(82);
  const Shape shape{2, 3, 2, 2};
  testing::LayerCase<double> lc;
  lc.name = "add, flatten";
  lc.inputs = {{"a", shape}, {"b", shape}};
  lc.forward = [](ExecContext& ctx, const std::vector<TensorD>& x, std::vector<TensorD>* y) {
    y->resize(2);
    add_forward(ctx, x[0], x[1], &(*y)[0]);
    flatten_forward(x[0], &(*y)[1]);
  };
  lc.backward = [&](ExecContext& ctx, const std::vector<TensorD>& dy, std::vector<TensorD>* dx) {
    TensorD ds;
    (*dx)[0].copy_from(dy[0]);
    (*dx)[1].copy_from(dy[0]);
    reshape_forward(dy[1], shape, &ds);
    accumulate(ctx, ds, &(*dx)[0]);
  };
  testing::check_layer_gradients(lc, ctx, &rng);
}

}  // namespace
}  // namespace transteleop
