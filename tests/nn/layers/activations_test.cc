#include "nn/layers/activations.h"

#include <gtest/gtest.h>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

// Inputs kept away from the kink at 0: |x| in [0.1, 2].
TensorD away_from_zero(const Shape& s, Rng* rng) {
  TensorD x = random_tensor(s, rng, 0.1, 2);
  for (int64_t i = 0; i < x.size(); ++i)
    if (rng->bernoulli(0.5)) x[i] = -x[i];
  return x;
}

template <typename Layer>
void check_activation(const char* name, Layer L, uint64_t seed) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(seed);
  auto lc = testing::unary_case(name, L, {2, 3, 4, 5}, away_from_zero);
  testing::check_layer_gradients(lc, ctx, &rng);
}

TEST(ActivationsTest, ReLU) { check_activation("ReLU", ReLUT<double>{}, 41); }
TEST(ActivationsTest, LeakyReLU) {
  check_activation("LeakyReLU(0.2)", LeakyReLUT<double>(0.2), 42);
}
TEST(ActivationsTest, Tanh) { check_activation("Tanh", TanhT<double>{}, 43); }
TEST(ActivationsTest, Sigmoid) { check_activation("Sigmoid", SigmoidT<double>{}, 44); }

TEST(ActivationsTest, InPlaceLeakyReLUMatchesOutOfPlace) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(45);
  Tensor x = tensor_cast<float>(away_from_zero({3, 40000}, &rng));
  Tensor y, inplace = x;
  LeakyReLU L(0.2);
  LeakyReLU::Cache c1, c2;
  L.forward(ctx, x, &y, &c1);
  L.forward(ctx, inplace, &inplace, &c2);
  EXPECT_EQ(testing::max_rel_diff(inplace, y), 0);
}

}  // namespace
}  // namespace transteleop
