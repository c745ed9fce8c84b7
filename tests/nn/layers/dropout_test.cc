#include "nn/layers/dropout.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

TEST(DropoutTest, GradientsWithAFixedMask) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(71);
  DropoutT<double> L(0.5);
  TensorD x = random_tensor({3, 4, 2, 2}, &rng);
  TensorD r = random_tensor(x.shape(), &rng);
  auto loss = [&] {
    Rng mask_rng(7);  // same mask every evaluation
    TensorD y;
    DropoutT<double>::Cache c;
    L.forward(ctx, x, &y, &c, &mask_rng);
    return testing::dot(y, r);
  };
  Rng mask_rng(7);
  TensorD y, dx;
  DropoutT<double>::Cache c;
  L.forward(ctx, x, &y, &c, &mask_rng);
  L.backward(ctx, r, c, &dx);
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"x", &x, &dx}}, loss, &rng));
}

TEST(DropoutTest, DropsAboutPAndKeepsTheMeanInTraining) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(72);
  Dropout L(0.3);
  Tensor x({100000});
  x.fill(1.f);
  Tensor y;
  Dropout::Cache c;
  L.forward(ctx, x, &y, &c, &rng);
  int64_t zeros = 0;
  double sum = 0;
  for (int64_t i = 0; i < y.size(); ++i) {
    zeros += y[i] == 0;
    sum += y[i];
  }
  EXPECT_NEAR(double(zeros) / y.size(), 0.3, 0.01);
  EXPECT_NEAR(sum / y.size(), 1.0, 0.02);
  ctx.training = false;
  L.forward(ctx, x, &y, &c, &rng);
  EXPECT_EQ(testing::max_rel_diff(y, x), 0);
}

}  // namespace
}  // namespace transteleop
