#include "nn/layers/dropout.h"

#include <gtest/gtest.h>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::TensorD;

// The same mask at every evaluation of the loss: each forward draws it from a fresh Rng(7).
TEST(DropoutTest, GradientsWithAFixedMask) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(71);
  DropoutT<double> L(0.5);
  DropoutT<double>::Cache c;
  testing::LayerCase<double> lc;
  lc.name = "Dropout(0.5)";
  lc.inputs = {{"x", {3, 4, 2, 2}}};
  lc.forward = [&](ExecContext& ctx, const std::vector<TensorD>& x, std::vector<TensorD>* y) {
    Rng mask_rng(7);
    y->resize(1);
    L.forward(ctx, x[0], &(*y)[0], &c, &mask_rng);
  };
  lc.backward = [&](ExecContext& ctx, const std::vector<TensorD>& dy, std::vector<TensorD>* dx) {
    L.backward(ctx, dy[0], c, &(*dx)[0]);
  };
  testing::check_layer_gradients(lc, ctx, &rng);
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
