#include "nn/layers/activations.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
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
void check_activation(const Layer& L, uint64_t seed) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(seed);
  TensorD x = away_from_zero({2, 3, 4, 5}, &rng);
  TensorD r = random_tensor(x.shape(), &rng);
  auto loss = [&] {
    TensorD y;
    typename Layer::Cache c;
    L.forward(ctx, x, &y, &c);
    return testing::dot(y, r);
  };
  TensorD y, dx;
  typename Layer::Cache c;
  L.forward(ctx, x, &y, &c);
  L.backward(ctx, r, c, &dx);
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"x", &x, &dx}}, loss, &rng));
}

TEST(ActivationsTest, ReLU) { check_activation(ReLUT<double>{}, 41); }
TEST(ActivationsTest, LeakyReLU) { check_activation(LeakyReLUT<double>(0.2), 42); }
TEST(ActivationsTest, Tanh) { check_activation(TanhT<double>{}, 43); }
TEST(ActivationsTest, Sigmoid) { check_activation(SigmoidT<double>{}, 44); }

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
