#include "train/layers/batch_norm.h"

#include <gtest/gtest.h>

#include "tests/train/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

void check_bn(const Shape& shape, bool training, uint64_t seed) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.training = training;
  Rng rng(seed);
  BatchNormT<double> L(shape[1]);
  L.gamma = random_tensor(L.gamma.shape(), &rng, 0.5, 1.5);
  L.beta = random_tensor(L.beta.shape(), &rng);
  L.running_mean = random_tensor(L.running_mean.shape(), &rng);
  L.running_var = random_tensor(L.running_var.shape(), &rng, 0.5, 2);
  TensorD x = random_tensor(shape, &rng, -2, 2);
  TensorD r = random_tensor(shape, &rng);
  const TensorD rm = L.running_mean, rv = L.running_var;
  auto loss = [&] {
    TensorD y;
    BatchNormT<double>::Cache c;
    L.forward(ctx, x, &y, &c);
    return testing::dot(y, r);
  };
  TensorD y, dx;
  BatchNormT<double>::Cache c;
  L.forward(ctx, x, &y, &c);
  L.backward(ctx, r, c, &dx);
  std::vector<GradVar> vars{{"x", &x, &dx}, {"gamma", &L.gamma, &L.dgamma}, {"beta", &L.beta, &L.dbeta}};
  EXPECT_GRADIENTS_OK(testing::check_gradients(vars, loss, &rng));
  if (!training) {
    EXPECT_EQ(testing::max_rel_diff(L.running_mean, rm), 0);
  }
}

TEST(BatchNormTest, GradientsTrain2d) { check_bn({3, 2, 3, 2}, true, 31); }
TEST(BatchNormTest, GradientsEval2d) { check_bn({3, 2, 3, 2}, false, 32); }
TEST(BatchNormTest, GradientsTrain1d) { check_bn({4, 5}, true, 33); }
TEST(BatchNormTest, GradientsEval1d) { check_bn({4, 5}, false, 34); }

TEST(BatchNormTest, TrainingNormalisesAndUpdatesRunningStatistics) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(35);
  BatchNormT<double> L(3);
  TensorD x = random_tensor({5, 3, 2, 2}, &rng, 1, 4);
  TensorD y;
  BatchNormT<double>::Cache c;
  L.forward(ctx, x, &y, &c);
  for (int ch = 0; ch < 3; ++ch) {
    double mean = 0, sq = 0, xmean = 0, xsq = 0;
    for (int n = 0; n < 5; ++n)
      for (int i = 0; i < 4; ++i) {
        mean += y[(n * 3 + ch) * 4 + i] / 20;
        xmean += x[(n * 3 + ch) * 4 + i] / 20;
      }
    for (int n = 0; n < 5; ++n)
      for (int i = 0; i < 4; ++i) {
        sq += std::pow(y[(n * 3 + ch) * 4 + i] - mean, 2) / 20;
        xsq += std::pow(x[(n * 3 + ch) * 4 + i] - xmean, 2) / 19;  // unbiased
      }
    EXPECT_NEAR(mean, 0, 1e-12);
    EXPECT_NEAR(sq, 1, 1e-4);  // eps = 1e-5 shrinks it slightly
    EXPECT_NEAR(L.running_mean[ch], 0.1 * xmean, 1e-12);
    EXPECT_NEAR(L.running_var[ch], 0.9 + 0.1 * xsq, 1e-12);
  }
}

}  // namespace
}  // namespace transteleop
