// bf16 mixed precision (fp32 master weights and accumulation, bf16 inputs to every matrix
// product) must train like fp32: a short run of a small conv + linear net from the same init on
// the same data must follow the fp32 loss curve.
#include <gtest/gtest.h>

#include <cmath>

#include "nn/init.h"
#include "nn/layers/tensor_ops.h"
#include "nn/net/blocks.h"
#include "train/losses/mse_loss.h"
#include "train/optim/adam.h"

namespace transteleop {
namespace {

std::vector<double> train_curve(bool bf16, int steps) {
  // (N, 1, 16, 16) -> (N, 8, 8, 8)
  ConvBlock conv({.in = 1, .out = 8, .kernel = 3, .stride = 2, .pad = 1, .bias = false,
                  .batch_norm = true, .act = Activation::kLeakyReLU});
  LinearBlock head({.in = 512, .out = 4});
  Rng init_rng(3);
  init_weight(&conv.layer.W, &init_rng);
  init_weight(&head.layer.W, &init_rng);
  std::vector<ParamRef> params;
  append_params("conv.", conv.params(), &params);
  append_params("head.", head.params(), &params);
  Adam adam(params, AdamOptions{0.01, 0.5, 0.999, 1e-8, 0});

  // Data: targets are a fixed smooth function of the image (its quadrant means).
  Rng data_rng(4);
  const int N = 64;
  Tensor x({N, 1, 16, 16}), target({N, 4});
  for (int64_t i = 0; i < x.size(); ++i) x[i] = float(data_rng.uniform(-1, 1));
  for (int n = 0; n < N; ++n)
    for (int q = 0; q < 4; ++q) {
      double s = 0;
      for (int h = 0; h < 8; ++h)
        for (int w = 0; w < 8; ++w) s += x[((n * 16) + (q / 2) * 8 + h) * 16 + (q % 2) * 8 + w];
      target[n * 4 + q] = float(s / 16);
    }
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.bf16 = bf16;
  std::vector<double> curve;
  Tensor flat, dpred, dflat, dmap;
  for (int s = 0; s < steps; ++s) {
    zero_grads(params);
    const Tensor& map = conv.forward(ctx, x);
    flatten_forward(map, &flat);
    const Tensor& pred = head.forward(ctx, flat);
    curve.push_back(mse_loss(pred, target, &dpred));
    head.backward(ctx, dpred, &dflat);
    reshape_forward(dflat, map.shape(), &dmap);
    conv.backward(ctx, dmap, nullptr);
    adam.step(pool);
  }
  return curve;
}

TEST(Bf16TrainingTest, ShortRunTracksTheFp32LossCurve) {
  const int steps = 30;
  const auto fp32 = train_curve(false, steps);
  const auto bf16 = train_curve(true, steps);
  EXPECT_LT(fp32.back(), 0.2 * fp32.front());  // the run really trains
  double worst = 0;
  for (int s = 0; s < steps; ++s) {
    // Within 10% of the fp32 loss, plus 0.2% of the initial loss (bf16's resolution floor).
    const double gap = std::abs(bf16[s] - fp32[s]);
    worst = std::max(worst, gap / fp32[s]);
    EXPECT_LT(gap, 0.1 * fp32[s] + 2e-3 * fp32.front())
        << "step " << s << ": fp32 " << fp32[s] << " bf16 " << bf16[s];
  }
  EXPECT_GT(worst, 0);  // bf16 was really used
  std::printf("loss %.4f -> %.4f (fp32), %.4f (bf16); worst relative gap %.3g\n", fp32.front(),
              fp32.back(), bf16.back(), worst);
}

}  // namespace
}  // namespace transteleop
