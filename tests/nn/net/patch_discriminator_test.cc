// The PatchGAN discriminator: its shapes (22x22 logits for a 96 input, the release's layer
// widths) and the layer-test template's gradient checks on the whole network in double (finite
// differences of the input and every parameter, a wrong backward caught, dx written and
// parameter gradients added to), unconditional and conditional.
#include "nn/net/patch_discriminator.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {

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
  std::vector<std::pair<std::string, Shape>> expected{{"layer0.conv.weight", {32, 1, 4, 4}},
                                                      {"layer0.conv.bias", {32}},
                                                      {"layer1.conv.weight", {64, 32, 4, 4}},
                                                      {"layer1.bn.weight", {64}},
                                                      {"layer1.bn.bias", {64}},
                                                      {"layer2.conv.weight", {128, 64, 4, 4}},
                                                      {"layer2.bn.weight", {128}},
                                                      {"layer2.bn.bias", {128}},
                                                      {"layer3.conv.weight", {1, 128, 4, 4}},
                                                      {"layer3.conv.bias", {1}}};
  const auto params = d.params();
  ASSERT_EQ(params.size(), expected.size());
  for (size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(params[i].name, expected[i].first);
    EXPECT_EQ(params[i].value->shape(), expected[i].second) << params[i].name;
  }
  EXPECT_EQ(d.buffers().size(), 4u);
}

// The template's checks on a narrow discriminator (3 channels wide): a 16 input gives
// 16 -> 8 -> 4 -> 3 -> 2, so every layer, BN and LeakyReLU included, sees several positions.
void check_gradients(int in_channels) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  PatchDiscriminatorConfig c;
  c.channels = 3;
  PatchDiscriminatorT<double> d(c, in_channels);
  Rng rng(2 + in_channels);
  const Shape x_shape{3, in_channels, 16, 16};
  ASSERT_EQ(d.forward(ctx, testing::random_tensor(x_shape, &rng)).shape(), (Shape{3, 1, 2, 2}));
  // Appended, not concatenated: GCC 12 at -O3 with the PCH reports a false -Warray-bounds on
  // `"literal" + std::to_string(n) + ")"` here.
  std::string name = "PatchDiscriminator(in ";
  name += std::to_string(in_channels);
  name += ')';
  auto lc = testing::net_case(name, d, x_shape);
  testing::check_layer_gradients(lc, ctx, &rng, 200);
}

TEST(PatchDiscriminatorTest, GradientsMatchFiniteDifferences) {
  check_gradients(1);
  check_gradients(2);
}

}  // namespace
}  // namespace transteleop
