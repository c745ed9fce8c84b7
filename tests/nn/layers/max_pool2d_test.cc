#include "nn/layers/max_pool2d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

TEST(MaxPool2dTest, Gradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(61);
  for (auto [k, s] : {std::pair{2, 2}, std::pair{3, 2}}) {
    MaxPool2dT<double> L(k, s);
    // Distinct values spaced 0.01 apart: no ties within 2 eps.
    TensorD x({2, 2, 7, 6});
    std::vector<int> perm(x.size());
    std::iota(perm.begin(), perm.end(), 0);
    for (size_t i = perm.size() - 1; i > 0; --i) std::swap(perm[i], perm[rng.index(i + 1)]);
    for (int64_t i = 0; i < x.size(); ++i) x[i] = 0.01 * perm[i];
    TensorD y, dx;
    MaxPool2dT<double>::Cache c;
    L.forward(ctx, x, &y, &c);
    TensorD r = random_tensor(y.shape(), &rng);
    auto loss = [&] {
      TensorD yy;
      MaxPool2dT<double>::Cache cc;
      L.forward(ctx, x, &yy, &cc);
      return testing::dot(yy, r);
    };
    L.backward(ctx, r, c, &dx);
    EXPECT_GRADIENTS_OK(testing::check_gradients({{"x", &x, &dx}}, loss, &rng));
  }
}

}  // namespace
}  // namespace transteleop
