// The blocks: parameter and buffer names (checkpoints store them), output shapes, and a
// finite-difference check in double of each block's input and parameter gradients, with and
// without BN, for every activation (fused into BN and not).
#include "nn/net/blocks.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {

using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

std::vector<std::string> names(const std::vector<ParamRefT<double>>& ps) {
  std::vector<std::string> n;
  for (auto& p : ps) n.push_back(p.name);
  return n;
}

// loss = sum(block(x) * r); checks dx and every parameter's gradient, then that the check fails
// when one coordinate of the first parameter's gradient is wrong.
template <typename Block, typename Forward>
void check_block(Block& block, TensorD x, Forward forward, uint64_t seed) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(seed);
  // Weights of order 1 keep the pre-activations spread out (away from the ReLU kinks).
  for (auto& p : block.params()) *p.value = random_tensor(p.value->shape(), &rng, -0.8, 0.8);
  const TensorD r = random_tensor(forward(ctx, block, x).shape(), &rng);
  auto loss = [&] { return testing::dot(forward(ctx, block, x), r); };
  for (auto& p : block.params()) p.grad->zero();
  loss();
  TensorD dx;
  block.backward(ctx, r, &dx);
  std::vector<GradVar> vars{{"x", &x, &dx}};
  for (auto& p : block.params()) vars.push_back({p.name, p.value, p.grad});
  EXPECT_GRADIENTS_OK(testing::check_gradients(vars, loss, &rng, 200));
  (*block.params()[0].grad)[0] += 0.01;
  EXPECT_FALSE(testing::check_gradients({vars[1]}, loss, &rng, 200).passed) << vars[1].name;
}

auto plain_forward = [](ExecContext& ctx, auto& block, const TensorD& x) -> const TensorD& {
  return block.forward(ctx, x);
};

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

TEST(BlocksTest, ConvBlockGradients) {
  Rng rng(2);
  for (const bool bn : {false, true})
    for (const Activation act : kAll) {
      SCOPED_TRACE(::testing::Message() << "bn " << bn << " act " << int(act));
      ConvBlockT<double> b(
          {.in = 2, .out = 3, .kernel = 3, .reflect_pad = 1, .batch_norm = bn, .act = act});
      check_block(b, random_tensor({3, 2, 5, 5}, &rng), plain_forward, 10 + int(act));
    }
  ConvBlockT<double> strided({.in = 2,
                              .out = 3,
                              .kernel = 3,
                              .stride = 2,
                              .pad = 1,
                              .bias = false,
                              .batch_norm = true,
                              .act = Activation::kLeakyReLU});
  check_block(strided, random_tensor({3, 2, 6, 6}, &rng), plain_forward, 20);
}

TEST(BlocksTest, DeconvBlockGradients) {
  Rng rng(3);
  for (const bool bn : {false, true})
    for (const Activation act : kAll) {
      SCOPED_TRACE(::testing::Message() << "bn " << bn << " act " << int(act));
      DeconvBlockT<double> b({.in = 3,
                              .out = 2,
                              .kernel = 3,
                              .stride = 2,
                              .pad = 1,
                              .output_pad = 1,
                              .bias = !bn,
                              .batch_norm = bn,
                              .act = act});
      check_block(b, random_tensor({2, 3, 3, 3}, &rng), plain_forward, 30 + int(act));
    }
}

TEST(BlocksTest, LinearBlockGradients) {
  Rng rng(4);
  for (const bool bn : {false, true})
    for (const Activation act : kAll) {
      SCOPED_TRACE(::testing::Message() << "bn " << bn << " act " << int(act));
      LinearBlockT<double> b({.in = 5, .out = 4, .batch_norm = bn, .act = act});
      check_block(b, random_tensor({6, 5}, &rng), plain_forward, 40 + int(act));
    }
}

// Dropout's mask is drawn from the Rng at each forward: the same seed for every loss evaluation
// keeps the mask fixed, so the finite differences see one function.
TEST(BlocksTest, ResidualBlockGradients) {
  Rng rng(5);
  ResidualBlockT<double> b({.channels = 2, .dropout = 0.3});
  auto forward = [](ExecContext& ctx, ResidualBlockT<double>& block,
                    const TensorD& x) -> const TensorD& {
    Rng mask_rng(77);
    return block.forward(ctx, x, &mask_rng);
  };
  check_block(b, random_tensor({3, 2, 4, 4}, &rng), forward, 50);
}

}  // namespace
}  // namespace transteleop
