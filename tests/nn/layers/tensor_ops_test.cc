#include "nn/layers/tensor_ops.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

// loss = sum(concat(a, b) * r): the backward split must route r's parts to a and b.
TEST(TensorOpsTest, ConcatGradients) {
  Rng rng(81);
  TensorD a = random_tensor({2, 3, 2, 2}, &rng), b = random_tensor({2, 1, 2, 2}, &rng);
  TensorD r = random_tensor({2, 4, 2, 2}, &rng);
  auto loss = [&] {
    TensorD y;
    concat_forward(a, b, &y);
    return testing::dot(y, r);
  };
  TensorD da, db;
  concat_backward(r, a.shape(), b.shape(), &da, &db);
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"a", &a, &da}, {"b", &b, &db}}, loss, &rng));
}

// loss = sum((a + b) * r) + sum(reshape(a) * s): a is used twice, its gradient accumulates.
TEST(TensorOpsTest, AddReshapeAndAccumulateGradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(82);
  TensorD a = random_tensor({2, 3, 2, 2}, &rng), b = random_tensor({2, 3, 2, 2}, &rng);
  TensorD r = random_tensor(a.shape(), &rng), s = random_tensor({2, 12}, &rng);
  auto loss = [&] {
    TensorD y, f;
    add_forward(ctx, a, b, &y);
    flatten_forward(a, &f);
    return testing::dot(y, r) + testing::dot(f, s);
  };
  TensorD da, db = r, ds;
  da.copy_from(r);
  reshape_forward(s, a.shape(), &ds);
  accumulate(ctx, ds, &da);
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"a", &a, &da}, {"b", &b, &db}}, loss, &rng));
}

}  // namespace
}  // namespace transteleop
