#include "nn/layers/linear.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

TEST(LinearTest, GradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(21);
  for (bool bias : {true, false}) {
    LinearT<double> L(7, 5, bias);
    L.W = random_tensor(L.W.shape(), &rng);
    if (bias) L.b = random_tensor(L.b.shape(), &rng);
    TensorD x = random_tensor({3, 7}, &rng);
    TensorD r = random_tensor({3, 5}, &rng);
    auto loss = [&] {
      TensorD y;
      LinearT<double>::Cache c;
      L.forward(ctx, x, &y, &c);
      return testing::dot(y, r);
    };
    TensorD y, dx;
    LinearT<double>::Cache c;
    L.forward(ctx, x, &y, &c);
    L.backward(ctx, r, c, &dx);
    std::vector<GradVar> vars{{"x", &x, &dx}, {"W", &L.W, &L.dW}};
    if (bias) vars.push_back({"b", &L.b, &L.db});
    EXPECT_GRADIENTS_OK(testing::check_gradients(vars, loss, &rng));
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
    L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
    L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
    Tensor x = tensor_cast<float>(random_tensor({n, in}, &rng));
    Tensor dy = tensor_cast<float>(random_tensor({n, out}, &rng));
    Tensor y_f, y_r, dx_f, dx_r;
    Linear::Cache cf, cr;
    L.forward(fast, x, &y_f, &cf);
    L.forward(ref, x, &y_r, &cr);
    EXPECT_LT(testing::max_rel_diff(y_f, y_r), 1e-5);
    L.backward(fast, dy, cf, &dx_f);
    Tensor dW_f = L.dW, db_f = L.db;
    L.dW.zero();
    L.db.zero();
    L.backward(ref, dy, cr, &dx_r);
    EXPECT_LT(testing::max_rel_diff(dx_f, dx_r), 1e-5);
    EXPECT_LT(testing::max_rel_diff(dW_f, L.dW), 1e-5);
    EXPECT_LT(testing::max_rel_diff(db_f, L.db), 1e-5);
  }
}

TEST(LinearTest, Bf16PathIsCloseToFp32) {
  ThreadPool pool(2);
  ExecContext fp32(&pool), bf16(&pool);
  bf16.bf16 = true;
  Rng rng(23);
  Linear L(300, 70, true);
  L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
  Tensor x = tensor_cast<float>(random_tensor({9, 300}, &rng));
  Tensor dy = tensor_cast<float>(random_tensor({9, 70}, &rng));
  Tensor y32, y16, dx32, dx16;
  Linear::Cache c32, c16;
  L.forward(fp32, x, &y32, &c32);
  L.forward(bf16, x, &y16, &c16);
  L.backward(fp32, dy, c32, &dx32);
  L.backward(bf16, dy, c16, &dx16);
  EXPECT_LT(testing::max_rel_diff(y16, y32), 2e-2);
  EXPECT_GT(testing::max_rel_diff(y16, y32), 0);
  EXPECT_LT(testing::max_rel_diff(dx16, dx32), 2e-2);
}

}  // namespace
}  // namespace transteleop
