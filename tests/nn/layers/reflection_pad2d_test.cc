#include "nn/layers/reflection_pad2d.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

TEST(ReflectionPad2dTest, Gradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(51);
  for (int pad : {1, 3}) {
    ReflectionPad2dT<double> L(pad);
    TensorD x = random_tensor({2, 2, 5, 4}, &rng);
    TensorD r = random_tensor({2, 2, 5 + 2 * pad, 4 + 2 * pad}, &rng);
    auto loss = [&] {
      TensorD y;
      ReflectionPad2dT<double>::Cache c;
      L.forward(ctx, x, &y, &c);
      return testing::dot(y, r);
    };
    TensorD y, dx(x.shape());
    dx.fill(1e30);  // the backward overwrites dx (a reused buffer holds the last step's values)
    ReflectionPad2dT<double>::Cache c;
    L.forward(ctx, x, &y, &c);
    L.backward(ctx, r, c, &dx);
    EXPECT_GRADIENTS_OK(testing::check_gradients({{"x", &x, &dx}}, loss, &rng));
  }
}

TEST(ReflectionPad2dTest, ReflectsWithoutRepeatingTheEdge) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  TensorD x2({1, 1, 2, 4});
  for (int i = 0; i < 8; ++i) x2[i] = i % 4;
  ReflectionPad2dT<double> L(1);
  TensorD y;
  ReflectionPad2dT<double>::Cache c;
  L.forward(ctx, x2, &y, &c);
  // Row 0 1 2 3 padded by 1 is 1 0 1 2 3 2.
  const double expected[6] = {1, 0, 1, 2, 3, 2};
  for (int j = 0; j < 6; ++j) EXPECT_EQ(y[6 + j], expected[j]);
}

}  // namespace
}  // namespace transteleop
