#include "nn/layers/batch_norm.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

void check_bn(const Shape& shape, bool training, uint64_t seed, Activation act = Activation::kNone) {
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
    L.forward(ctx, x, &y, &c, act);
    return testing::dot(y, r);
  };
  TensorD y, dx;
  BatchNormT<double>::Cache c;
  L.forward(ctx, x, &y, &c, act);
  L.backward(ctx, r, c, &dx, act);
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
// The fused (leaky) ReLU after the normalisation, forward and backward.
TEST(BatchNormTest, GradientsTrainFusedLeakyReLU) {
  check_bn({3, 2, 3, 2}, true, 36, Activation::kLeakyReLU);
}
TEST(BatchNormTest, GradientsTrainFusedReLU) {
  check_bn({3, 2, 3, 2}, true, 37, Activation::kReLU);
}
TEST(BatchNormTest, GradientsEvalFusedLeakyReLU) {
  check_bn({4, 5}, false, 38, Activation::kLeakyReLU);
}

// The fused activation gives what BN followed by a separate activation gives (float, in place as
// the model's blocks run it, odd map sizes for the vector loops' tails).
TEST(BatchNormTest, FusedActivationMatchesSeparateLayers) {
  ThreadPool pool(2);
  for (const bool training : {true, false}) {
    for (const Activation act : {Activation::kReLU, Activation::kLeakyReLU}) {
      const float slope = act == Activation::kReLU ? 0.f : float(kLeakyReLUSlope);
      ExecContext ctx(&pool);
      ctx.training = training;
      Rng rng(40);
      BatchNorm fused(5), plain(5);
      fused.gamma = tensor_cast<float>(random_tensor(fused.gamma.shape(), &rng, 0.5, 1.5));
      fused.beta = tensor_cast<float>(random_tensor(fused.beta.shape(), &rng));
      plain.gamma = fused.gamma, plain.beta = fused.beta;
      const Tensor x = tensor_cast<float>(random_tensor({3, 5, 7, 9}, &rng, -2, 2));
      const Tensor dy = tensor_cast<float>(random_tensor(x.shape(), &rng));
      Tensor y_fused = x, dx_fused;
      BatchNorm::Cache cf;
      fused.forward(ctx, y_fused, &y_fused, &cf, act);
      fused.backward(ctx, dy, cf, &dx_fused, act);
      Tensor y_plain, dz, dx_plain;
      BatchNorm::Cache cp;
      plain.forward(ctx, x, &y_plain, &cp);
      dz.resize(x.shape());
      for (int64_t i = 0; i < x.size(); ++i) {
        dz[i] = y_plain[i] > 0 ? dy[i] : slope * dy[i];
        y_plain[i] = y_plain[i] > 0 ? y_plain[i] : slope * y_plain[i];
      }
      plain.backward(ctx, dz, cp, &dx_plain);
      EXPECT_LT(testing::max_rel_diff(y_fused, y_plain), 1e-6) << training << " " << slope;
      EXPECT_LT(testing::max_rel_diff(dx_fused, dx_plain), 1e-5) << training << " " << slope;
      EXPECT_LT(testing::max_rel_diff(fused.dgamma, plain.dgamma), 1e-5) << training << " " << slope;
      EXPECT_LT(testing::max_rel_diff(fused.dbeta, plain.dbeta), 1e-5) << training << " " << slope;
      EXPECT_GT(testing::max_rel_diff(dx_fused, dy), 0.01);  // the gradient did pass through BN
    }
  }
}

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
