// Gradient storage (nn/param.h): a network run forward only holds no gradient memory; a
// backward, zero_grads or allocate_grads sizes every gradient as its parameter, and a backward
// still accumulates into what is there.
#include "nn/param.h"

#include <gtest/gtest.h>

#include "nn/layers/linear.h"
#include "nn/net/transteleop_net.h"

namespace transteleop {
namespace {

// A small Transteleop (every layer kind of the real one: STN, convs, residual blocks, linear
// layers, BatchNorm, deconvs) on 32x32 images.
TransteleopNet small_net() {
  TransteleopConfig cfg;
  cfg.image_size = 32;
  cfg.base_channels = 4;
  cfg.residual_blocks = 1;
  cfg.pose_width = cfg.zr_width = 16;
  cfg.joint_hidden = {8};
  return TransteleopNet(cfg);
}

// small_net() with its weights drawn from rng.
TransteleopNet initialized_net(Rng* rng) {
  TransteleopNet net = small_net();
  net.init(rng);
  return net;
}

Tensor random_images(int n, int size, Rng* rng) {
  Tensor x({n, 1, size, size});
  for (int64_t i = 0; i < x.size(); ++i) x[i] = float(rng->uniform(-1, 1));
  return x;
}

int64_t grad_floats(const std::vector<ParamRef>& params) {
  int64_t n = 0;
  for (const auto& p : params) n += p.grad->size();
  return n;
}

void expect_sized(const std::vector<ParamRef>& params) {
  for (const auto& p : params) EXPECT_EQ(p.grad->shape(), p.value->shape()) << p.name;
}

TEST(GradStorageTest, ForwardOnlyNetHoldsNoGradients) {
  Rng rng(1);
  TransteleopNet net = initialized_net(&rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.training = false;
  const Tensor x = random_images(2, 32, &rng);
  net.forward(ctx, x, &rng);
  net.forward(ctx, x, &rng);
  const auto params = net.params();
  ASSERT_GT(params.size(), 20u);
  for (const auto& p : params) EXPECT_EQ(p.grad->size(), 0) << p.name << " holds a gradient";
  EXPECT_EQ(grad_floats(params), 0);
}

TEST(GradStorageTest, BackwardAllocatesEveryGradient) {
  Rng rng(2);
  TransteleopNet net = initialized_net(&rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  const Tensor x = random_images(2, 32, &rng);
  const TransteleopNet::Outputs out = net.forward(ctx, x, &rng);
  Tensor d_image(out.image->shape()), d_joints(out.joints->shape());
  d_image.fill(0.1f);
  d_joints.fill(0.1f);
  net.backward(ctx, d_image, d_joints);
  const auto params = net.params();
  expect_sized(params);
  EXPECT_EQ(grad_floats(params), net.num_params());
}

TEST(GradStorageTest, AllocateAndZeroGradsSizeEveryGradient) {
  for (const bool use_zero_grads : {false, true}) {
    TransteleopNet net = small_net();
    const auto params = net.params();
    if (use_zero_grads) {
      ThreadPool pool(2);
      zero_grads(params, pool);
    } else {
      allocate_grads(params);
    }
    expect_sized(params);
    for (const auto& p : params)
      for (int64_t i = 0; i < p.grad->size(); ++i) ASSERT_EQ((*p.grad)[i], 0.f) << p.name;
  }
}

// The first backward starts from zero, a second one adds to it, zero_grads clears it.
TEST(GradStorageTest, BackwardAccumulatesIntoTheAllocatedGradient) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Linear L(3, 2);
  for (int64_t i = 0; i < L.W.size(); ++i) L.W[i] = 0.1f * float(i + 1);
  EXPECT_EQ(L.dW.size(), 0);
  Tensor x({1, 3}), y, dy({1, 2}), dx;
  x.fill(1.f);
  dy.fill(1.f);
  Linear::Cache c;
  L.forward(ctx, x, &y, &c);
  L.backward(ctx, dy, c, &dx);
  ASSERT_EQ(L.dW.shape(), L.W.shape());
  EXPECT_EQ(L.dW[0], 1.f);
  EXPECT_EQ(L.db[0], 1.f);
  L.backward(ctx, dy, c, &dx);
  EXPECT_EQ(L.dW[0], 2.f);
  EXPECT_EQ(L.db[1], 2.f);
  zero_grads(L.params());
  EXPECT_EQ(L.dW[0], 0.f);
  EXPECT_EQ(L.db[1], 0.f);
}

}  // namespace
}  // namespace transteleop
