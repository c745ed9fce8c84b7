// Meta-test: the gradient check must catch a wrong backward. A linear layer's correct backward
// passes; the same backward with one plausible bug (dx from W^T instead of W on a square layer is
// invisible to shapes; here: a slope off by 1%, a dropped bias term, a single corrupted
// coordinate) must fail.
#include <gtest/gtest.h>

#include "nn/layers/activations.h"
#include "nn/layers/linear.h"
#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

enum class Bug { kNone, kScaledDx, kTransposedWeight, kOneCoordinate, kLeakySlope };

testing::GradCheckResult run(Bug bug) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(111);
  LinearT<double> L(4, 4, true);
  L.W = random_tensor(L.W.shape(), &rng);
  L.b = random_tensor(L.b.shape(), &rng);
  LeakyReLUT<double> act(0.2);
  TensorD x = random_tensor({3, 4}, &rng), r = random_tensor({3, 4}, &rng);
  auto loss = [&] {
    TensorD h, y;
    LinearT<double>::Cache c;
    LeakyReLUT<double>::Cache ca;
    L.forward(ctx, x, &h, &c);
    act.forward(ctx, h, &y, &ca);
    return testing::dot(y, r);
  };
  TensorD h, y, dh, dx;
  LinearT<double>::Cache c;
  LeakyReLUT<double>::Cache ca;
  L.forward(ctx, x, &h, &c);
  act.forward(ctx, h, &y, &ca);
  LeakyReLUT<double> wrong_act(bug == Bug::kLeakySlope ? 0.3 : 0.2);
  wrong_act.backward(ctx, r, ca, &dh);
  if (bug == Bug::kTransposedWeight) {
    // dx = dh W^T: the classic transposition slip (same shape on a square layer).
    L.backward(ctx, dh, c, &dx);
    dx.resize({3, 4});
    for (int n = 0; n < 3; ++n)
      for (int i = 0; i < 4; ++i) {
        double s = 0;
        for (int o = 0; o < 4; ++o) s += dh[n * 4 + o] * L.W[i * 4 + o];
        dx[n * 4 + i] = s;
      }
  } else {
    L.backward(ctx, dh, c, &dx);
  }
  if (bug == Bug::kScaledDx)
    for (int64_t i = 0; i < dx.size(); ++i) dx[i] *= 1.01;
  if (bug == Bug::kOneCoordinate) L.dW[5] += 1e-3;
  return testing::check_gradients({{"x", &x, &dx}, {"W", &L.W, &L.dW}, {"b", &L.b, &L.db}}, loss, &rng);
}

TEST(GradCheckTest, CorrectBackwardPasses) { EXPECT_GRADIENTS_OK(run(Bug::kNone)); }
TEST(GradCheckTest, ScaledBackwardFails) { EXPECT_FALSE(run(Bug::kScaledDx).passed); }
TEST(GradCheckTest, TransposedWeightFails) { EXPECT_FALSE(run(Bug::kTransposedWeight).passed); }
TEST(GradCheckTest, OneWrongCoordinateFails) { EXPECT_FALSE(run(Bug::kOneCoordinate).passed); }
TEST(GradCheckTest, WrongActivationSlopeFails) { EXPECT_FALSE(run(Bug::kLeakySlope).passed); }

}  // namespace
}  // namespace transteleop
