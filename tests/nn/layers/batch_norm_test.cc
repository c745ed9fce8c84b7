#include "nn/layers/batch_norm.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

// The case of L with the fused activation act, in place (y aliases x)
// when in_place, as the models' blocks run it. Draws gamma in [0.5, 1.5] and the running
// variance in [0.5, 2].
template <typename T>
testing::LayerCase<T> bn_case(BatchNormT<T>& L, typename BatchNormT<T>::Cache* c,
                              const Shape& shape, Activation act, bool in_place) {
  testing::LayerCase<T> lc;
  lc.name = "BatchNorm(" + std::to_string(L.channels) + ") activation " + std::to_string(int(act));
  lc.inputs = {{"x", shape, testing::uniform_fill(-2, 2)}};
  lc.params = L.params();
  lc.init = [&L](Rng* rng) {
    L.gamma = tensor_cast<T>(random_tensor(L.gamma.shape(), rng, 0.5, 1.5));
    L.beta = tensor_cast<T>(random_tensor(L.beta.shape(), rng));
    L.running_mean = tensor_cast<T>(random_tensor(L.running_mean.shape(), rng));
    L.running_var = tensor_cast<T>(random_tensor(L.running_var.shape(), rng, 0.5, 2));
  };
  lc.forward = [&L, c, act, in_place](ExecContext& ctx, const std::vector<TensorT<T>>& x,
                                             std::vector<TensorT<T>>* y) {
    *c = {};
    y->resize(1);
    TensorT<T>& out = (*y)[0];
    if (in_place) out.copy_from(x[0]);
    L.forward(ctx, in_place ? out : x[0], &out, c, act);
  };
  lc.backward = [&L, c, act](ExecContext& ctx, const std::vector<TensorT<T>>& dy,
                                    std::vector<TensorT<T>>* dx) {
    L.backward(ctx, dy[0], *c, &(*dx)[0], act);
  };
  return lc;
}

void check_bn(const Shape& shape, bool training, uint64_t seed, Activation act = Activation::kNone) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.training = training;
  Rng rng(seed);
  BatchNormT<double> L(shape[1]);
  BatchNormT<double>::Cache c;
  auto lc = bn_case(L, &c, shape, act, false);
  TensorD drawn_running_mean;
  lc.init = [&, draw = lc.init](Rng* r) {
    draw(r);
    drawn_running_mean = L.running_mean;
  };
  testing::check_layer_gradients(lc, ctx, &rng);
  if (!training) {
    EXPECT_EQ(testing::max_rel_diff(L.running_mean, drawn_running_mean), 0);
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
TEST(BatchNormTest, GradientsTrainFusedReLU) { check_bn({3, 2, 3, 2}, true, 37, Activation::kReLU); }
TEST(BatchNormTest, GradientsEvalFusedLeakyReLU) {
  check_bn({4, 5}, false, 38, Activation::kLeakyReLU);
}

// BatchNorm L followed by a separate (leaky) ReLU of slope `slope`, out of place.
testing::LayerCase<float> bn_then_activation_case(BatchNorm& L, BatchNorm::Cache* c,
                                                  const Shape& shape, float slope) {
  testing::LayerCase<float> lc;
  lc.name = "BatchNorm(" + std::to_string(L.channels) + ") then slope " + std::to_string(slope);
  lc.inputs = {{"x", shape, testing::uniform_fill(-2, 2)}};
  lc.params = L.params();
  auto z = std::make_shared<Tensor>();  // the normalised, not yet activated values
  lc.forward = [&L, c, z, slope](ExecContext& ctx, const std::vector<Tensor>& x,
                                 std::vector<Tensor>* y) {
    *c = {};
    L.forward(ctx, x[0], z.get(), c);
    y->resize(1);
    Tensor& out = (*y)[0];
    out.resize(z->shape());
    for (int64_t i = 0; i < out.size(); ++i) out[i] = (*z)[i] > 0 ? (*z)[i] : slope * (*z)[i];
  };
  lc.backward = [&L, c, z, slope](ExecContext& ctx, const std::vector<Tensor>& dy,
                                  std::vector<Tensor>* dx) {
    Tensor dz(dy[0].shape());
    for (int64_t i = 0; i < dz.size(); ++i) dz[i] = (*z)[i] > 0 ? dy[0][i] : slope * dy[0][i];
    L.backward(ctx, dz, *c, &(*dx)[0]);
  };
  return lc;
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
      BatchNorm::Cache cf, cp;
      const Shape shape{3, 5, 7, 9};
      auto fused_case = bn_case(fused, &cf, shape, act, true);
      auto plain_case = bn_then_activation_case(plain, &cp, shape, slope);
      fused_case.init = [&](Rng* r) {
        fused.gamma = tensor_cast<float>(random_tensor(fused.gamma.shape(), r, 0.5, 1.5));
        fused.beta = tensor_cast<float>(random_tensor(fused.beta.shape(), r));
        plain.gamma = fused.gamma, plain.beta = fused.beta;
      };
      const auto values = testing::draw_values(fused_case, ctx, &rng);
      const auto run_fused = testing::run_path(ctx, fused_case, values);
      const auto run_plain = testing::run_path(ctx, plain_case, values);
      const std::string what =
          "training " + std::to_string(training) + " slope " + std::to_string(slope);
      testing::expect_close(run_fused, run_plain, fused_case, 1e-5, what);
      EXPECT_LT(testing::max_rel_diff(run_fused.y[0], run_plain.y[0]), 1e-6) << what;
      EXPECT_GT(testing::max_rel_diff(run_fused.dx[0], values.dy[0]), 0.01)
          << "the gradient did pass through BN";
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
