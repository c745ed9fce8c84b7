#include <gtest/gtest.h>

#include <cmath>

#include "nn/init.h"
#include "train/optim/adam.h"
#include "train/optim/sgd.h"
#include "train/optim/step_lr.h"

namespace transteleop {
namespace {

// f(p) = 0.5 * sum c_i (p_i - t_i)^2: gradient c_i (p_i - t_i).
void quadratic_grad(const Tensor& p, const Tensor& target, const Tensor& curv, Tensor* g) {
  for (int64_t i = 0; i < p.size(); ++i) (*g)[i] = curv[i] * (p[i] - target[i]);
}

TEST(AdamTest, FirstStepMovesEachCoordinateByLrAndConvergesOnAQuadratic) {
  ThreadPool pool(2);
  Rng rng(121);
  Tensor p({50000}), g({50000}), target({50000}), curv({50000});
  for (int64_t i = 0; i < p.size(); ++i) {
    p[i] = float(rng.uniform(-1, 1));
    target[i] = float(rng.uniform(-1, 1));
    curv[i] = float(rng.uniform(0.1, 10));
  }
  Adam adam({{"p", &p, &g}}, AdamOptions{0.01, 0.5, 0.999, 1e-8, 0});
  const Tensor p0 = p;
  quadratic_grad(p, target, curv, &g);
  adam.step(pool);
  // Bias-corrected first step: m/(1-b1) = g, v/(1-b2) = g^2, so the step is lr * sign(g).
  for (int64_t i = 0; i < 1000; ++i)
    if (std::abs(g[i]) > 1e-3) {
      EXPECT_NEAR(p0[i] - p[i], 0.01f * (g[i] > 0 ? 1 : -1), 1e-5);
    }
  for (int it = 0; it < 2000; ++it) {
    quadratic_grad(p, target, curv, &g);
    adam.step(pool);
  }
  double err = 0;
  for (int64_t i = 0; i < p.size(); ++i) err = std::max(err, double(std::abs(p[i] - target[i])));
  EXPECT_LT(err, 0.02);
  EXPECT_EQ(adam.steps(), 2001);
}

TEST(SgdTest, MomentumFollowsTheHeavyBallRecurrence) {
  ThreadPool pool(1);
  Tensor p({1}), g({1});
  p[0] = 1;
  Sgd sgd({{"p", &p, &g}}, SgdOptions{0.1, 0.9, 0});
  // f = p^2 / 2: v_k = 0.9 v_{k-1} + p_{k-1}; p_k = p_{k-1} - 0.1 v_k.
  double pe = 1, ve = 0;
  for (int k = 0; k < 20; ++k) {
    g[0] = p[0];
    sgd.step(pool);
    ve = 0.9 * ve + pe;
    pe -= 0.1 * ve;
    EXPECT_NEAR(p[0], pe, 1e-5);
  }
}

TEST(StepLrTest, DecaysByGammaEveryStep) {
  StepLr s(0.002, 30, 0.1);
  EXPECT_DOUBLE_EQ(s.lr(0), 0.002);
  EXPECT_DOUBLE_EQ(s.lr(29), 0.002);
  EXPECT_NEAR(s.lr(30), 0.0002, 1e-12);
  EXPECT_NEAR(s.lr(95), 0.000002, 1e-15);
}

TEST(InitTest, NormalStatisticsAndSeededDeterminism) {
  Rng a(5), b(5);
  Tensor w({200000}), w2({200000}), gamma({200000});
  init_weight(&w, &a);
  init_weight(&w2, &b);
  init_bn_gamma(&gamma, &a);
  double mean = 0, sq = 0, gmean = 0;
  for (int64_t i = 0; i < w.size(); ++i) {
    mean += w[i] / w.size();
    sq += double(w[i]) * w[i] / w.size();
    gmean += gamma[i] / w.size();
    ASSERT_EQ(w[i], w2[i]);
  }
  EXPECT_NEAR(mean, 0, 3e-4);
  EXPECT_NEAR(std::sqrt(sq), 0.02, 3e-4);
  EXPECT_NEAR(gmean, 1, 3e-4);
}

}  // namespace
}  // namespace transteleop
