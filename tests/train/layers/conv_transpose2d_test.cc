#include "train/layers/conv_transpose2d.h"

#include <gtest/gtest.h>

#include "tests/train/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

struct DeconvCase {
  int cin, cout, k, s, p, op, h, w;
  bool bias;
};

TEST(ConvTranspose2dTest, GradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(11);
  for (const DeconvCase& dc : {DeconvCase{2, 3, 3, 2, 1, 1, 3, 4, true},
                               DeconvCase{3, 2, 3, 1, 1, 0, 4, 3, false},
                               DeconvCase{2, 2, 4, 2, 1, 0, 3, 3, true}}) {
    ConvTranspose2dT<double> L(dc.cin, dc.cout, dc.k, dc.s, dc.p, dc.op, dc.bias);
    L.W = random_tensor(L.W.shape(), &rng);
    if (dc.bias) L.b = random_tensor(L.b.shape(), &rng);
    TensorD x = random_tensor({2, dc.cin, dc.h, dc.w}, &rng);
    TensorD r = random_tensor(L.output_shape(x.shape()), &rng);
    auto loss = [&] {
      TensorD y;
      ConvTranspose2dT<double>::Cache c;
      L.forward(ctx, x, &y, &c);
      return testing::dot(y, r);
    };
    TensorD y, dx;
    ConvTranspose2dT<double>::Cache c;
    L.forward(ctx, x, &y, &c);
    L.backward(ctx, r, c, &dx);
    std::vector<GradVar> vars{{"x", &x, &dx}, {"W", &L.W, &L.dW}};
    if (dc.bias) vars.push_back({"b", &L.b, &L.db});
    EXPECT_GRADIENTS_OK(testing::check_gradients(vars, loss, &rng));
  }
}

TEST(ConvTranspose2dTest, OutputShapeFollowsPyTorch) {
  ConvTranspose2d L(4, 2, 3, 2, 1, 1, true);
  // (H - 1) s - 2p + k + op: 6 -> 12, the decoder's doubling.
  EXPECT_EQ(L.output_shape({1, 4, 6, 6}), Shape({1, 2, 12, 12}));
}

TEST(ConvTranspose2dTest, FastPathMatchesReference) {
  ThreadPool pool(2);
  ExecContext fast(&pool), ref(&pool);
  ref.fast = false;
  Rng rng(12);
  int compared = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const int cin = 1 + int(rng.index(6)), cout = 1 + int(rng.index(5));
    const int k = 1 + int(rng.index(4)), s = 1 + int(rng.index(2)), p = int(rng.index(k));
    const int op = int(rng.index(s));
    const int h = 1 + int(rng.index(9)), w = 1 + int(rng.index(8)), n = 1 + int(rng.index(5));
    const bool bias = rng.bernoulli(0.5);
    ConvTranspose2d L(cin, cout, k, s, p, op, bias);
    if ((h - 1) * s - 2 * p + k + op <= 0 || (w - 1) * s - 2 * p + k + op <= 0) continue;
    ++compared;
    L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
    if (bias) L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
    Tensor x = tensor_cast<float>(random_tensor({n, cin, h, w}, &rng));
    Tensor dy = tensor_cast<float>(random_tensor(L.output_shape(x.shape()), &rng));
    Tensor y_f, y_r, dx_f, dx_r;
    ConvTranspose2d::Cache cf, cr;
    L.forward(fast, x, &y_f, &cf);
    L.forward(ref, x, &y_r, &cr);
    EXPECT_LT(testing::max_rel_diff(y_f, y_r), 1e-5) << "trial " << trial;
    L.backward(fast, dy, cf, &dx_f);
    Tensor dW_f = L.dW, db_f = L.db;
    L.dW.zero();
    if (bias) L.db.zero();
    L.backward(ref, dy, cr, &dx_r);
    EXPECT_LT(testing::max_rel_diff(dx_f, dx_r), 1e-5) << "trial " << trial;
    EXPECT_LT(testing::max_rel_diff(dW_f, L.dW), 1e-5) << "trial " << trial;
    if (bias) {
      EXPECT_LT(testing::max_rel_diff(db_f, L.db), 1e-5) << "trial " << trial;
    }
  }
  EXPECT_GE(compared, 5);
}

}  // namespace
}  // namespace transteleop
