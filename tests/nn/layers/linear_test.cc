#include "nn/layers/linear.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {

std::string linear_name(int in, int out, bool bias) {
  return "Linear(" + std::to_string(in) + "->" + std::to_string(out) + (bias ? ", bias)" : ")");
}

TEST(LinearTest, GradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(21);
  for (bool bias : {true, false}) {
    LinearT<double> L(7, 5, bias);
    auto lc = testing::unary_case(linear_name(7, 5, bias), L, {3, 7});
    testing::check_layer_gradients(lc, ctx, &rng);
  }
}

TEST(LinearTest, FastPathMatchesReference) {
  ThreadPool pool(2);
  ExecContext fast(&pool), ref(&pool);
  ref.fast = false;
  Rng rng(22);
  for (int trial = 0; trial < 6; ++trial) {
    const int n = 1 + int(rng.index(9)), in = 1 + int(rng.index(70)), out = 1 + int(rng.index(90));
    Linear L(in, out, true);
    auto lc = testing::unary_case(linear_name(in, out, true), L, {n, in});
    testing::check_paths(lc, &rng, {{"reference", &ref}, {"fast", &fast, 1e-5}},
                         "trial " + std::to_string(trial));
  }
}

TEST(LinearTest, Bf16PathIsCloseToFp32) {
  ThreadPool pool(2);
  ExecContext fp32(&pool), bf16(&pool);
  bf16.bf16 = true;
  Rng rng(23);
  Linear L(300, 70, true);
  auto lc = testing::unary_case(linear_name(300, 70, true), L, {9, 300});
  const auto runs = testing::check_paths(lc, &rng, {{"fp32", &fp32}, {"bf16", &bf16, 2e-2}});
  EXPECT_GT(testing::max_rel_diff(runs[1].y[0], runs[0].y[0]), 0) << "bf16 really was used";
}

}  // namespace
}  // namespace transteleop
