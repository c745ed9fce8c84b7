#include "nn/layers/reflection_pad2d.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::TensorD;

// (The template's backward runs into a dx holding garbage: a reused buffer holds the last
// step's values, and the backward must overwrite them.)
TEST(ReflectionPad2dTest, Gradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(51);
  for (int pad : {1, 3}) {
    ReflectionPad2dT<double> L(pad);
    auto lc = testing::unary_case("ReflectionPad2d(" + std::to_string(pad) + ")", L, {2, 2, 5, 4});
    testing::check_layer_gradients(lc, ctx, &rng);
  }
}

TEST(ReflectionPad2dTest, ReflectsWithoutRepeatingTheEdge) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  TensorD x2({1, 1, 2, 4});
  for (int i = 0; i < 8; ++i) x2[i] = i % 4;
  ReflectionPad2dT<double> L(1);
  TensorD y;
  ReflectionPad2dT<double>::Cache c;
  L.forward(ctx, x2, &y, &c);
  // Row 0 1 2 3 padded by 1 is 1 0 1 2 3 2.
  const double expected[6] = {1, 0, 1, 2, 3, 2};
  for (int j = 0; j < 6; ++j) EXPECT_EQ(y[6 + j], expected[j]);
}

}  // namespace
}  // namespace transteleop
