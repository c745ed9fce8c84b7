#include "nn/layers/max_pool2d.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <string>
#include <vector>

#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::TensorD;

// Distinct values spaced 0.01 apart, in a random order: no ties within 2 eps.
TensorD distinct_values(const Shape& s, Rng* rng) {
  TensorD x(s);
  std::vector<int> perm(x.size());
  std::iota(perm.begin(), perm.end(), 0);
  for (size_t i = perm.size() - 1; i > 0; --i) std::swap(perm[i], perm[rng->index(i + 1)]);
  for (int64_t i = 0; i < x.size(); ++i) x[i] = 0.01 * perm[i];
  return x;
}

TEST(MaxPool2dTest, Gradients) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(61);
  for (auto [k, s] : {std::pair{2, 2}, std::pair{3, 2}}) {
    MaxPool2dT<double> L(k, s);
    auto lc = testing::unary_case("MaxPool2d(" + std::to_string(k) + ", " + std::to_string(s) + ")",
                                  L, {2, 2, 7, 6}, distinct_values);
    testing::check_layer_gradients(lc, ctx, &rng);
  }
}

}  // namespace
}  // namespace transteleop
