#include "nn/layers/conv_transpose2d.h"

#include <gtest/gtest.h>

#include "nn/kernels/gemm.h"
#include "tests/nn/grad_check.h"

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

// The oneDNN primitive path (>= 16 channels on both sides) against the direct loops: random odd
// shapes, output padding, channel counts off the 16-channel blocking, 2 and 3 threads; fp32 to
// 1e-5 and bf16 to 2e-2 of the reference, forward and both backward passes.
TEST(ConvTranspose2dTest, PrimitivePathMatchesReference) {
  Rng rng(13);
  int used = 0, compared = 0;
  for (int trial = 0; trial < 12; ++trial) {
    ThreadPool pool(2 + trial % 2);
    ExecContext ref(&pool), fast(&pool), bf16(&pool);
    ref.fast = false;
    bf16.bf16 = true;
    const int cin = 16 + int(rng.index(25)), cout = 16 + int(rng.index(25));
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
    const Shape ys = L.output_shape(x.shape());
    Tensor dy = tensor_cast<float>(random_tensor(ys, &rng));
    ConvPrimitiveShape ps;
    ps.transposed = true;
    ps.n = n, ps.in_channels = cin, ps.in_h = h, ps.in_w = w;
    ps.out_channels = cout, ps.out_h = ys[2], ps.out_w = ys[3], ps.kernel = k, ps.stride = s, ps.pad = p;
    const bool usable = conv_primitive_usable(ps, pool.num_threads());
    used += usable;
    // (CPUs below AVX-512 have no bf16 primitives: the bf16 context then takes im2col + GEMM.)
    ConvPrimitiveShape ps16 = ps;
    ps16.bf16 = true;
    const bool usable16 = conv_primitive_usable(ps16, pool.num_threads());
    EXPECT_EQ(usable16, usable && bf16_kernels_native()) << "trial " << trial;
    // Contexts 3 and 4: the backward forced onto the primitives and onto im2col (either may be
    // this CPU's default behind a primitive forward).
    ExecContext back_prim(&pool), back_gemm(&pool);
    back_prim.conv_backward = ExecContext::ConvBackward::kPrimitives;
    back_gemm.conv_backward = ExecContext::ConvBackward::kGemm;
    Tensor y[5], dx[5], dW[5], db[5];
    ExecContext* ctxs[5] = {&ref, &fast, &bf16, &back_prim, &back_gemm};
    for (int i = 0; i < 5; ++i) {
      ConvTranspose2d::Cache c;
      L.dW.zero();
      if (bias) L.db.zero();
      L.forward(*ctxs[i], x, &y[i], &c);
      L.backward(*ctxs[i], dy, c, &dx[i]);
      if (i > 0) {
        EXPECT_EQ(c.backend == ConvBackend::kPrimitives, i == 2 ? usable16 : usable) << "the layer takes the primitive path iff usable";
      }
      dW[i] = L.dW;
      db[i] = L.db;
    }
    for (int i = 1; i < 5; ++i) {
      const double tol = i == 2 ? 2e-2 : 1e-5;
      EXPECT_LT(testing::max_rel_diff(y[i], y[0]), tol) << "trial " << trial << " ctx " << i;
      EXPECT_LT(testing::max_rel_diff(dx[i], dx[0]), tol) << "trial " << trial << " ctx " << i;
      EXPECT_LT(testing::max_rel_diff(dW[i], dW[0]), tol) << "trial " << trial << " ctx " << i;
      if (bias) {
        EXPECT_LT(testing::max_rel_diff(db[i], db[0]), tol) << "trial " << trial << " ctx " << i;
      }
    }
    EXPECT_GT(testing::max_rel_diff(y[2], y[1]), 0) << "bf16 really was used, trial " << trial;
  }
  EXPECT_GE(compared, 8);
  EXPECT_GE(used, compared - 2) << "most trials must take the primitive path";
}

}  // namespace
}  // namespace transteleop
