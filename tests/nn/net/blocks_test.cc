// The blocks: parameter and buffer names (checkpoints store them), output shapes, and the
// layer-test template's gradient checks (finite differences in double of the input and every
// parameter, a wrong backward caught, dx written and parameter gradients added to) on each
// block, with and without BN, for every activation (fused into BN and not).
#include "nn/net/blocks.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {

using testing::random_tensor;
using testing::TensorD;

std::vector<std::string> names(const std::vector<ParamRefT<double>>& ps) {
  std::vector<std::string> n;
  for (auto& p : ps) n.push_back(p.name);
  return n;
}

const Activation kAll[] = {Activation::kNone, Activation::kReLU, Activation::kLeakyReLU,
                           Activation::kTanh};

TEST(BlocksTest, NamesFollowThePyTorchModules) {
  ConvBlockT<double> conv({.in = 2, .out = 3, .reflect_pad = 1, .bias = false, .batch_norm = true});
  EXPECT_EQ(names(conv.params()),
            (std::vector<std::string>{"conv.weight", "bn.weight", "bn.bias"}));
  EXPECT_EQ(names(conv.buffers()), (std::vector<std::string>{"bn.running_mean", "bn.running_var"}));
  LinearBlockT<double> fc({.in = 2, .out = 3});
  EXPECT_EQ(names(fc.params()), (std::vector<std::string>{"fc.weight", "fc.bias"}));
  EXPECT_TRUE(fc.buffers().empty());
  DeconvBlockT<double> deconv({.in = 2, .out = 3, .batch_norm = true});
  EXPECT_EQ(names(deconv.params()),
            (std::vector<std::string>{"deconv.weight", "deconv.bias", "bn.weight", "bn.bias"}));
  ResidualBlockT<double> res({.channels = 2});
  EXPECT_EQ(
      names(res.params()),
      (std::vector<std::string>{"branch1.conv.weight", "branch1.bn.weight", "branch1.bn.bias",
                                "branch2.conv.weight", "branch2.bn.weight", "branch2.bn.bias"}));
  EXPECT_EQ(names(res.buffers()),
            (std::vector<std::string>{"branch1.bn.running_mean", "branch1.bn.running_var",
                                      "branch2.bn.running_mean", "branch2.bn.running_var"}));
}

TEST(BlocksTest, OptionsSetTheShapes) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(1);
  const TensorD x = random_tensor({2, 2, 6, 6}, &rng);
  ConvBlockT<double> pad_conv({.in = 2, .out = 3, .kernel = 7, .reflect_pad = 3});
  EXPECT_EQ(pad_conv.forward(ctx, x).shape(), (Shape{2, 3, 6, 6}));
  ConvBlockT<double> strided({.in = 2, .out = 4, .kernel = 3, .stride = 2, .pad = 1});
  EXPECT_EQ(strided.forward(ctx, x).shape(), (Shape{2, 4, 3, 3}));
  DeconvBlockT<double> up({.in = 2, .out = 1, .kernel = 3, .stride = 2, .pad = 1, .output_pad = 1});
  EXPECT_EQ(up.forward(ctx, x).shape(), (Shape{2, 1, 12, 12}));
}

// A block's case name: its kind, whether it has BN, its activation.
std::string block_name(const char* kind, bool bn, Activation act) {
  const char* act_names[] = {"none", "ReLU", "LeakyReLU", "Tanh"};
  return std::string(kind) + (bn ? "(bn, " : "(") + act_names[int(act)] + ")";
}

// The template's gradient checks on make(bn, act), a block taking x_shape, for every (bn, act).
template <typename MakeBlock>
void check_every_variant(const char* kind, const Shape& x_shape, uint64_t seed, MakeBlock make) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(seed);
  for (const bool bn : {false, true})
    for (const Activation act : kAll) {
      auto block = make(bn, act);
      auto lc = testing::net_case(block_name(kind, bn, act), block, x_shape);
      testing::check_layer_gradients(lc, ctx, &rng, 200);
    }
}

TEST(BlocksTest, ConvBlockGradients) {
  check_every_variant("ConvBlock", {3, 2, 5, 5}, 2, [](bool bn, Activation act) {
    return ConvBlockT<double>(
        {.in = 2, .out = 3, .kernel = 3, .reflect_pad = 1, .batch_norm = bn, .act = act});
  });
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(20);
  ConvBlockT<double> strided({.in = 2,
                              .out = 3,
                              .kernel = 3,
                              .stride = 2,
                              .pad = 1,
                              .bias = false,
                              .batch_norm = true,
                              .act = Activation::kLeakyReLU});
  auto lc = testing::net_case("ConvBlock(stride 2, bn, LeakyReLU)", strided, {3, 2, 6, 6});
  testing::check_layer_gradients(lc, ctx, &rng, 200);
}

TEST(BlocksTest, DeconvBlockGradients) {
  check_every_variant("DeconvBlock", {2, 3, 3, 3}, 3, [](bool bn, Activation act) {
    return DeconvBlockT<double>({.in = 3,
                                 .out = 2,
                                 .kernel = 3,
                                 .stride = 2,
                                 .pad = 1,
                                 .output_pad = 1,
                                 .bias = !bn,
                                 .batch_norm = bn,
                                 .act = act});
  });
}

TEST(BlocksTest, LinearBlockGradients) {
  check_every_variant("LinearBlock", {6, 5}, 4, [](bool bn, Activation act) {
    return LinearBlockT<double>({.in = 5, .out = 4, .batch_norm = bn, .act = act});
  });
}

// Dropout's mask is drawn from the Rng at each forward: the same seed for every loss evaluation
// keeps the mask fixed, so the finite differences see one function.
TEST(BlocksTest, ResidualBlockGradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(5);
  ResidualBlockT<double> b({.channels = 2, .dropout = 0.3});
  auto lc =
      testing::net_case("ResidualBlock(dropout 0.3)", b, {3, 2, 4, 4}, testing::uniform_fill(),
                        [&b](ExecContext& ctx, const TensorD& x) -> const TensorD& {
                          Rng mask_rng(77);
                          return b.forward(ctx, x, &mask_rng);
                        });
  testing::check_layer_gradients(lc, ctx, &rng, 200);
}

}  // namespace
}  // namespace transteleop
