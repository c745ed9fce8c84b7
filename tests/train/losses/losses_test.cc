#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"
#include "train/losses/bce_with_logits_loss.h"
#include "train/losses/joint_limit_loss.h"
#include "train/losses/mse_loss.h"
#include "train/losses/reconstruction_loss.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

TEST(LossesTest, WeightedL2ReconstructionGradients) {
  Rng rng(101);
  TensorD pred = random_tensor({2, 1, 4, 5}, &rng), target = random_tensor(pred.shape(), &rng);
  TensorD alpha = random_tensor(pred.shape(), &rng, 0, 1), dpred;
  reconstruction_loss(ReconstructionNorm::kL2, pred, target, alpha, &dpred);
  auto loss = [&] { return reconstruction_loss<double>(ReconstructionNorm::kL2, pred, target, alpha, nullptr); };
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"pred", &pred, &dpred}}, loss, &rng));
}

TEST(LossesTest, WeightedL1ReconstructionGradients) {
  Rng rng(102);
  TensorD pred = random_tensor({2, 1, 4, 5}, &rng), target = pred, alpha = random_tensor(pred.shape(), &rng, 0, 1);
  // Residuals of magnitude >= 0.1: away from the kink of |r|.
  for (int64_t i = 0; i < target.size(); ++i)
    target[i] = pred[i] + (rng.bernoulli(0.5) ? 1 : -1) * rng.uniform(0.1, 1);
  TensorD dpred;
  reconstruction_loss(ReconstructionNorm::kL1, pred, target, alpha, &dpred);
  auto loss = [&] { return reconstruction_loss<double>(ReconstructionNorm::kL1, pred, target, alpha, nullptr); };
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"pred", &pred, &dpred}}, loss, &rng));
}

TEST(LossesTest, ReconstructionWeightsPixels) {
  TensorD pred({1, 1, 1, 2}), target({1, 1, 1, 2}), alpha({1, 1, 1, 2});
  pred[0] = 1, pred[1] = 1, target[0] = 0, target[1] = 0, alpha[0] = 1, alpha[1] = 0;
  // Only the alpha = 1 pixel counts, and the mean is over both pixels: 1 / 2.
  EXPECT_DOUBLE_EQ(reconstruction_loss<double>(ReconstructionNorm::kL2, pred, target, alpha, nullptr), 0.5);
}

TEST(LossesTest, MseGradients) {
  Rng rng(103);
  TensorD pred = random_tensor({3, 22}, &rng), target = random_tensor({3, 22}, &rng), dpred;
  mse_loss(pred, target, &dpred);
  auto loss = [&] { return mse_loss<double>(pred, target, nullptr); };
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"pred", &pred, &dpred}}, loss, &rng));
}

TEST(LossesTest, BceWithLogitsGradientsAndStability) {
  Rng rng(104);
  TensorD x = random_tensor({2, 1, 3, 3}, &rng, -4, 4), t = random_tensor(x.shape(), &rng, 0, 1), dx;
  bce_with_logits_loss(x, t, &dx);
  auto loss = [&] { return bce_with_logits_loss<double>(x, t, nullptr); };
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"logits", &x, &dx}}, loss, &rng));
  TensorD big({2}), tgt({2});
  big[0] = 500, big[1] = -500, tgt[0] = 1, tgt[1] = 0;
  const double l = bce_with_logits_loss<double>(big, tgt, nullptr);
  EXPECT_TRUE(std::isfinite(l));
  EXPECT_LT(l, 1e-100);
}

TEST(LossesTest, JointLimitHingeGradients) {
  Rng rng(105);
  const int J = 6;
  TensorD lo({J}), hi({J});
  for (int j = 0; j < J; ++j) lo[j] = -0.5, hi[j] = 0.5 + 0.1 * j;
  // Values at least 0.05 from either limit (away from the hinge kinks).
  TensorD q({4, J});
  for (int64_t i = 0; i < q.size(); ++i) {
    double v;
    do v = rng.uniform(-1.5, 1.5);
    while (std::abs(v - lo[i % J]) < 0.05 || std::abs(v - hi[i % J]) < 0.05);
    q[i] = v;
  }
  TensorD dq;
  const double l = joint_limit_loss(q, lo, hi, &dq);
  EXPECT_GT(l, 0);
  auto loss = [&] { return joint_limit_loss<double>(q, lo, hi, nullptr); };
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"q", &q, &dq}}, loss, &rng));
}

}  // namespace
}  // namespace transteleop
