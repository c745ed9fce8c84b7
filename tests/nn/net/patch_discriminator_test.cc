// The PatchGAN discriminator: its shapes (22x22 logits for a 96 input, the release's layer
// widths) and a finite-difference check of the whole network in double (input and every
// parameter), unconditional and conditional.
#include "nn/net/patch_discriminator.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {

using testing::GradVar;
using testing::TensorD;

TEST(PatchDiscriminatorTest, ReleaseShapes) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  PatchDiscriminator d(PatchDiscriminatorConfig{}, 1);
  Rng rng(1);
  init_release_params(d.params(), &rng);
  Tensor x({2, 1, 96, 96});
  for (int64_t i = 0; i < x.size(); ++i) x[i] = float(rng.uniform(-1, 1));
  EXPECT_EQ(d.forward(ctx, x).shape(), (Shape{2, 1, 22, 22}));
  // Conv4 1->32 (bias), 32->64 (BN), 64->128 (BN), 128->1 (bias).
  std::vector<std::pair<std::string, Shape>> expected{
      {"layer0.conv.weight", {32, 1, 4, 4}}, {"layer0.conv.bias", {32}},
      {"layer1.conv.weight", {64, 32, 4, 4}}, {"layer1.bn.weight", {64}}, {"layer1.bn.bias", {64}},
      {"layer2.conv.weight", {128, 64, 4, 4}}, {"layer2.bn.weight", {128}}, {"layer2.bn.bias", {128}},
      {"layer3.conv.weight", {1, 128, 4, 4}}, {"layer3.conv.bias", {1}}};
  const auto params = d.params();
  ASSERT_EQ(params.size(), expected.size());
  for (size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(params[i].name, expected[i].first);
    EXPECT_EQ(params[i].value->shape(), expected[i].second) << params[i].name;
  }
  EXPECT_EQ(d.buffers().size(), 4u);
}

void check_gradients(int in_channels) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  PatchDiscriminatorConfig c;
  c.channels = 3;
  PatchDiscriminatorT<double> d(c, in_channels);
  Rng rng(2 + in_channels);
  // Weights of order 1 keep the pre-activations spread out (away from the LeakyReLU kink).
  for (auto& p : d.params()) *p.value = testing::random_tensor(p.value->shape(), &rng, -0.8, 0.8);
  TensorD x = testing::random_tensor({3, in_channels, 16, 16}, &rng);  // 16 -> 8 -> 4 -> 3 -> 2
  const TensorD& y0 = d.forward(ctx, x);
  ASSERT_EQ(y0.shape(), (Shape{3, 1, 2, 2}));
  const TensorD r = testing::random_tensor(y0.shape(), &rng);
  auto loss = [&] { return testing::dot(d.forward(ctx, x), r); };
  for (auto& p : d.params()) p.grad->zero();
  loss();
  TensorD dx;
  d.backward(ctx, r, &dx);
  std::vector<GradVar> vars{{"x", &x, &dx}};
  for (auto& p : d.params()) vars.push_back({p.name, p.value, p.grad});
  EXPECT_GRADIENTS_OK(testing::check_gradients(vars, loss, &rng, 200));
  // The check can fail: a wrong coordinate of a BN layer's gradient is caught.
  (*d.params()[3].grad)[0] += 0.01;
  EXPECT_FALSE(testing::check_gradients({vars[4]}, loss, &rng, 200).passed) << vars[4].name;
}

TEST(PatchDiscriminatorTest, GradientsMatchFiniteDifferences) {
  check_gradients(1);
  check_gradients(2);
}

}  // namespace
}  // namespace transteleop
