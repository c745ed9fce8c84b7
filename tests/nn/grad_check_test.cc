// Meta-test: the gradient check must catch a wrong backward. A linear layer's correct backward
// passes; the same backward with one plausible bug (dx from W^T instead of W on a square layer is
// invisible to shapes; here: a slope off by 1%, a dropped bias term, a single corrupted
// coordinate) must fail. Then the same for the layer-test template (tests/nn/layer_test.h): each
// of its checks reports a layer whose backward breaks the contract that check is about.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <vector>

#include "nn/layers/activations.h"
#include "nn/layers/linear.h"
#include "tests/nn/layer_test.h"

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
  return testing::check_gradients({{"x", &x, &dx}, {"W", &L.W, &L.dW}, {"b", &L.b, &L.db}}, loss,
                                  &rng);
}

TEST(GradCheckTest, CorrectBackwardPasses) { EXPECT_GRADIENTS_OK(run(Bug::kNone)); }
TEST(GradCheckTest, ScaledBackwardFails) { EXPECT_FALSE(run(Bug::kScaledDx).passed); }
TEST(GradCheckTest, TransposedWeightFails) { EXPECT_FALSE(run(Bug::kTransposedWeight).passed); }
TEST(GradCheckTest, OneWrongCoordinateFails) { EXPECT_FALSE(run(Bug::kOneCoordinate).passed); }
TEST(GradCheckTest, WrongActivationSlopeFails) { EXPECT_FALSE(run(Bug::kLeakySlope).passed); }

enum class LayerBug { kNone, kScaledDx, kUnwrittenDx, kAssignedDW };

// A linear layer's case, its backward broken by bug.
void check_linear(LayerBug bug) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(112);
  LinearT<double> L(4, 3, true);
  LinearT<double>::Cache c;
  auto lc = testing::unary_case("Linear(4->3, bias)", L, {2, 4}, testing::uniform_fill(), &c);
  lc.backward = [&L, &c, bug](ExecContext& ctx, const std::vector<TensorD>& dy,
                              std::vector<TensorD>* dx) {
    const TensorD dW_before = L.dW, dx_before = (*dx)[0];
    L.backward(ctx, dy[0], c, &(*dx)[0]);
    if (bug == LayerBug::kScaledDx)
      for (int64_t i = 0; i < (*dx)[0].size(); ++i) (*dx)[0][i] *= 1.01;
    if (bug == LayerBug::kUnwrittenDx) (*dx)[0][5] = dx_before[5];
    if (bug == LayerBug::kAssignedDW)
      for (int64_t i = 0; i < L.dW.size(); ++i) L.dW[i] -= dW_before[i];
  };
  testing::check_layer_gradients(lc, ctx, &rng);
}

TEST(LayerTestTemplateTest, CorrectBackwardPasses) { check_linear(LayerBug::kNone); }
TEST(LayerTestTemplateTest, ScaledInputGradientFails) {
  EXPECT_NONFATAL_FAILURE(check_linear(LayerBug::kScaledDx), "worst ratio");
}
TEST(LayerTestTemplateTest, UnwrittenInputGradientFails) {
  EXPECT_NONFATAL_FAILURE(check_linear(LayerBug::kUnwrittenDx), "worst ratio");
}
TEST(LayerTestTemplateTest, AssignedParameterGradientFails) {
  EXPECT_NONFATAL_FAILURE(check_linear(LayerBug::kAssignedDW), "did not add to dweight");
}

// A fast path whose forward is off the reference's by 1e-3 in one coordinate.
void check_off_fast_path(double off) {
  ThreadPool pool(1);
  ExecContext fast(&pool), ref(&pool);
  ref.fast = false;
  Rng rng(113);
  Linear L(5, 4, true);
  auto lc = testing::unary_case("Linear(5->4, bias)", L, {3, 5});
  lc.forward = [&L, forward = lc.forward, off](ExecContext& ctx, const std::vector<Tensor>& x,
                                               std::vector<Tensor>* y) {
    forward(ctx, x, y);
    if (ctx.fast) (*y)[0][0] += float(off);
  };
  testing::check_paths(lc, &rng, {{"reference", &ref}, {"fast", &fast, 1e-5}});
}

TEST(LayerTestTemplateTest, FastPathOnTheReferencePasses) { check_off_fast_path(0); }
TEST(LayerTestTemplateTest, FastPathOffTheReferenceFails) {
  EXPECT_NONFATAL_FAILURE(check_off_fast_path(1e-3), "fast against reference: output 0");
}

}  // namespace
}  // namespace transteleop
