#include "nn/layers/conv2d.h"

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "nn/kernels/gemm.h"
#include "nn/kernels/im2col.h"
#include "nn/kernels/winograd.h"
#include "nn/layers/conv_primitive_layer.h"
#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::GradVar;
using testing::random_tensor;
using testing::TensorD;

// One forward and backward pass of L in ctx from zeroed gradients.
struct ConvRun {
  Tensor y, dx, dW, db;
  bool primitive = false;  // the layer took the oneDNN primitive path
};
ConvRun run_conv(ExecContext& ctx, Conv2d& L, const Tensor& x, const Tensor& dy) {
  ConvRun r;
  Conv2d::Cache c;
  L.dW.zero();
  if (L.has_bias) L.db.zero();
  L.forward(ctx, x, &r.y, &c);
  L.backward(ctx, dy, c, &r.dx);
  r.dW = L.dW;
  r.db = L.db;
  r.primitive = c.backend == ConvBackend::kPrimitives;
  return r;
}

// Run a within tol (max_rel_diff) of run ref in y, dx, dW and, with a bias, db.
void expect_close(const ConvRun& a, const ConvRun& ref, double tol, bool bias, const std::string& what) {
  EXPECT_LT(testing::max_rel_diff(a.y, ref.y), tol) << what;
  EXPECT_LT(testing::max_rel_diff(a.dx, ref.dx), tol) << what;
  EXPECT_LT(testing::max_rel_diff(a.dW, ref.dW), tol) << what;
  if (bias) {
    EXPECT_LT(testing::max_rel_diff(a.db, ref.db), tol) << what;
  }
}

struct ConvCase {
  int cin, cout, k, s, p, h, w;
  bool bias;
};

TEST(Conv2dTest, GradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(1);
  for (const ConvCase& cc : {ConvCase{2, 3, 3, 1, 1, 5, 4, true}, ConvCase{3, 2, 3, 2, 1, 7, 6, false},
                             ConvCase{1, 2, 7, 1, 0, 8, 9, true}, ConvCase{2, 2, 5, 2, 2, 6, 5, true}}) {
    Conv2dT<double> L(cc.cin, cc.cout, cc.k, cc.s, cc.p, cc.bias);
    L.W = random_tensor(L.W.shape(), &rng);
    if (cc.bias) L.b = random_tensor(L.b.shape(), &rng);
    TensorD x = random_tensor({2, cc.cin, cc.h, cc.w}, &rng);
    TensorD r = random_tensor(L.output_shape(x.shape()), &rng);
    auto loss = [&] {
      TensorD y;
      Conv2dT<double>::Cache c;
      L.forward(ctx, x, &y, &c);
      return testing::dot(y, r);
    };
    TensorD y, dx;
    Conv2dT<double>::Cache c;
    L.forward(ctx, x, &y, &c);
    L.backward(ctx, r, c, &dx);
    std::vector<GradVar> vars{{"x", &x, &dx}, {"W", &L.W, &L.dW}};
    if (cc.bias) vars.push_back({"b", &L.b, &L.db});
    EXPECT_GRADIENTS_OK(testing::check_gradients(vars, loss, &rng));
  }
}

// The im2col + GEMM path against the direct loops, random odd shapes, 2 threads.
TEST(Conv2dTest, FastPathMatchesReference) {
  ThreadPool pool(2);
  ExecContext fast(&pool), ref(&pool);
  ref.fast = false;
  Rng rng(2);
  for (int trial = 0; trial < 8; ++trial) {
    const int cin = 1 + int(rng.index(6)), cout = 1 + int(rng.index(7));
    const int k = 1 + 2 * int(rng.index(3)), s = 1 + int(rng.index(2)), p = int(rng.index(k));
    const int h = k + int(rng.index(12)), w = k + int(rng.index(13)), n = 1 + int(rng.index(5));
    const bool bias = rng.bernoulli(0.5);
    Conv2d L(cin, cout, k, s, p, bias);
    L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
    if (bias) L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
    Tensor x = tensor_cast<float>(random_tensor({n, cin, h, w}, &rng));
    Tensor dy = tensor_cast<float>(random_tensor(L.output_shape(x.shape()), &rng));
    Tensor y_f, y_r, dx_f, dx_r;
    Conv2d::Cache cf, cr;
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
}

// The oneDNN primitive path (>= 16 channels on both sides) against the direct loops: random odd
// shapes and channel counts that are not multiples of the 16-channel blocking, 2 and 3 threads
// (uneven chunks, so primitives of several batch sizes share one reordered weight copy), fp32
// to 1e-5 and bf16 to 2e-2 of the reference, forward and both backward passes.
TEST(Conv2dTest, PrimitivePathMatchesReference) {
  Rng rng(5);
  int used = 0;
  for (int trial = 0; trial < 10; ++trial) {
    ThreadPool pool(2 + trial % 2);
    ExecContext ref(&pool), fast(&pool), bf16(&pool);
    ref.fast = false;
    fast.winograd = false;  // (3x3 stride-1 trials would take our Winograd kernels on AVX2 CPUs)
    bf16.bf16 = true;
    const int cin = 16 + int(rng.index(25)), cout = 16 + int(rng.index(25));
    const int k = 1 + 2 * int(rng.index(3)), s = 1 + int(rng.index(2)), p = int(rng.index(k));
    const int h = k + int(rng.index(11)), w = k + int(rng.index(12)), n = 1 + int(rng.index(5));
    const bool bias = rng.bernoulli(0.5);
    Conv2d L(cin, cout, k, s, p, bias);
    L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
    if (bias) L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
    Tensor x = tensor_cast<float>(random_tensor({n, cin, h, w}, &rng));
    const Shape ys = L.output_shape(x.shape());
    Tensor dy = tensor_cast<float>(random_tensor(ys, &rng));
    ConvPrimitiveShape ps;
    ps.n = n, ps.in_channels = cin, ps.in_h = h, ps.in_w = w;
    ps.out_channels = cout, ps.out_h = ys[2], ps.out_w = ys[3], ps.kernel = k, ps.stride = s, ps.pad = p;
    const bool usable = conv_primitive_usable(ps, pool.num_threads());
    used += usable;
    // (CPUs below AVX-512 have no bf16 primitives: the bf16 context then takes im2col + GEMM.)
    ConvPrimitiveShape ps16 = ps;
    ps16.bf16 = true;
    const bool usable16 = conv_primitive_usable(ps16, pool.num_threads());
    EXPECT_EQ(usable16, usable && bf16_kernels_native()) << "trial " << trial;
    ExecContext* ctxs[3] = {&ref, &fast, &bf16};
    ConvRun r[3];
    for (int i = 0; i < 3; ++i) {
      r[i] = run_conv(*ctxs[i], L, x, dy);
      if (i > 0) {
        EXPECT_EQ(r[i].primitive, i == 1 ? usable : usable16) << "the layer takes the primitive path iff usable";
      }
    }
    for (int i = 1; i < 3; ++i) {
      expect_close(r[i], r[0], i == 1 ? 1e-5 : 2e-2, bias,
                   "trial " + std::to_string(trial) + " ctx " + std::to_string(i));
    }
    EXPECT_GT(testing::max_rel_diff(r[2].y, r[1].y), 0) << "bf16 really was used, trial " << trial;
    // Both backward kernels behind a primitive forward, whichever this CPU's default is.
    for (const auto cb : {ExecContext::ConvBackward::kPrimitives, ExecContext::ConvBackward::kGemm}) {
      ExecContext forced(&pool);
      forced.winograd = false;
      forced.conv_backward = cb;
      const ConvRun rf = run_conv(forced, L, x, dy);
      EXPECT_EQ(rf.primitive, usable) << "trial " << trial;
      expect_close(rf, r[0], 1e-5, bias,
                   "trial " + std::to_string(trial) + " backward forced onto " +
                       (cb == ExecContext::ConvBackward::kGemm ? "im2col" : "primitives"));
    }
  }
  EXPECT_GE(used, 8) << "most trials must take the primitive path";
}

// The Winograd kernels (3x3, stride 1, fp32; the residual blocks' convs): oneDNN's where it has
// them (AVX-512), else ours (nn/kernels/winograd.h, both tile sizes), against the reference
// and the direct kernels: random channel counts off the 16-channel blocking, padded and
// unpadded, odd maps, 2 and 3 threads (so odd and even product item counts), and the residual
// blocks' 8x8 -> 6x6 unpadded map. Winograd rounds differently from the direct sum, so it is held
// to 1e-5 of the output scale and required to differ from the direct result.
TEST(Conv2dTest, WinogradPathMatchesReference) {
  Rng rng(11);
  int used = 0, tiles[4] = {};
  for (int trial = 0; trial < 12; ++trial) {
    ThreadPool pool(2 + trial % 2);
    ExecContext ref(&pool), wino(&pool), direct(&pool);
    ref.fast = false;
    direct.winograd = false;
    const int cin = 16 * (1 + int(rng.index(3))), cout = 16 * (1 + int(rng.index(3)));
    int p = int(rng.index(2));
    int h = 4 + int(rng.index(11)), w = 4 + int(rng.index(11)), n = 1 + int(rng.index(5));
    if (trial == 0) h = w = 8, p = 0;  // the residual blocks' map
    const bool bias = rng.bernoulli(0.5);
    Conv2d L(cin, cout, 3, 1, p, bias);
    L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
    if (bias) L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
    Tensor x = tensor_cast<float>(random_tensor({n, cin, h, w}, &rng));
    const Shape ys = L.output_shape(x.shape());
    Tensor dy = tensor_cast<float>(random_tensor(ys, &rng));
    ConvPrimitiveShape ps;
    ps.n = n - n / pool.num_threads() * (pool.num_threads() - 1);  // the last chunk
    ps.in_channels = cin, ps.in_h = h, ps.in_w = w, ps.out_channels = cout, ps.out_h = ys[2];
    ps.out_w = ys[3], ps.kernel = 3, ps.stride = 1, ps.pad = p, ps.winograd = true;
    const bool is_wino = conv_primitive_is_winograd(ps) || conv2d_uses_our_winograd(wino, L);
    EXPECT_NE(conv_primitive_is_winograd(ps) && conv2d_uses_our_winograd(wino, L), true) << "one Winograd at most";
    EXPECT_FALSE(conv2d_uses_our_winograd(direct, L));
    used += is_wino;
    if (conv2d_uses_our_winograd(wino, L)) ++tiles[winograd_tile_for(ys[2], ys[3])];
    ExecContext* ctxs[3] = {&ref, &wino, &direct};
    ConvRun r[3];
    for (int i = 0; i < 3; ++i) r[i] = run_conv(*ctxs[i], L, x, dy);
    for (int i = 1; i < 3; ++i) {
      expect_close(r[i], r[0], 1e-5, bias, "trial " + std::to_string(trial) + " ctx " + std::to_string(i));
    }
    if (is_wino) {
      EXPECT_GT(testing::max_rel_diff(r[1].y, r[2].y), 0) << "Winograd really was used, trial " << trial;
    }
  }
  EXPECT_GE(used, 9) << "most trials must take the Winograd kernels";
  if (!conv_winograd_available()) {
    EXPECT_GE(tiles[2], 3) << "F(2x2, 3x3) trials";
    EXPECT_GE(tiles[3], 3) << "F(3x3, 3x3) trials";
  }
  std::printf("note: oneDNN ISA %s: %s Winograd kernels checked (ours: %d trials F(2x2, 3x3), %d F(3x3, 3x3))\n",
              onednn_cpu_isa(), conv_winograd_available() ? "oneDNN's" : "our", tiles[2], tiles[3]);
}

// The tile choice: F(3x3, 3x3) where it needs fewer products (the residual blocks' 6x6 maps),
// F(2x2, 3x3) where the 3x3 tiles would mostly fall past the map.
TEST(Conv2dTest, WinogradTileIsTheOneWithFewerProducts) {
  EXPECT_EQ(winograd_tile_for(6, 6), 3);    // 4 tiles x 25 against 9 x 16
  EXPECT_EQ(winograd_tile_for(4, 4), 2);    // 4 x 16 against 4 x 25
  EXPECT_EQ(winograd_tile_for(12, 12), 3);  // 16 x 25 against 36 x 16
  EXPECT_EQ(winograd_tile_for(2, 2), 2);    // 1 x 16 against 1 x 25
  EXPECT_EQ(winograd_tile_for(3, 3), 3);    // 1 x 25 against 4 x 16
}

// A Winograd layer on a batch of at least twice the thread count runs as one whole-batch call on
// an OpenMP team (conv_primitive_layer.h): still the reference's result, and the same bytes on
// a second run (the team's weight-gradient reduction is deterministic).
TEST(Conv2dTest, WinogradWholeBatchCallMatchesReferenceAndRepeats) {
  if (!conv_winograd_available())
    GTEST_SKIP() << "oneDNN has no Winograd kernels on this CPU (ISA " << onednn_cpu_isa()
                 << "; oneDNN 2.6 has them for AVX-512 only)";
  ThreadPool pool(2);
  ExecContext ref(&pool), wino(&pool);
  ref.fast = false;
  Rng rng(12);
  Conv2d L(32, 48, 3, 1, 0, true);
  L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
  L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
  const Tensor x = tensor_cast<float>(random_tensor({6, 32, 8, 8}, &rng));
  const Tensor dy = tensor_cast<float>(random_tensor(L.output_shape(x.shape()), &rng));
  ConvPrimitiveShape ps, whole;
  ps.n = 6, ps.in_channels = 32, ps.in_h = 8, ps.in_w = 8, ps.out_channels = 48, ps.out_h = 6, ps.out_w = 6;
  ps.kernel = 3, ps.winograd = true;
  ASSERT_TRUE(whole_batch_call(wino, ps, &whole));
  EXPECT_EQ(whole.omp_threads, 2);
  ExecContext* ctxs[3] = {&ref, &wino, &wino};
  ConvRun r[3];
  for (int i = 0; i < 3; ++i) r[i] = run_conv(*ctxs[i], L, x, dy);
  expect_close(r[1], r[0], 1e-5, true, "whole-batch call");
  EXPECT_EQ(testing::max_rel_diff(r[2].y, r[1].y), 0);
  EXPECT_EQ(testing::max_rel_diff(r[2].dx, r[1].dx), 0);
  EXPECT_EQ(testing::max_rel_diff(r[2].dW, r[1].dW), 0);
}

// The direct loops of thin-output unpadded layers (the 32 -> 1 output conv's kind) against the
// reference: widths below, at and above the 64-column segments and off the 16-lane vectors.
TEST(Conv2dTest, DirectThinOutputPathMatchesReference) {
  ThreadPool pool(2);
  ExecContext fast(&pool), ref(&pool);
  ref.fast = false;
  Rng rng(6);
  for (int trial = 0; trial < 8; ++trial) {
    const int cout = 1 + int(rng.index(3)), cin = cout + int(rng.index(20));
    const int k = 1 + int(rng.index(9));
    const int h = k + int(rng.index(9)), w = k + int(rng.index(90)), n = 1 + int(rng.index(4));
    const bool bias = rng.bernoulli(0.5);
    Conv2d L(cin, cout, k, 1, 0, bias);
    L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
    if (bias) L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
    Tensor x = tensor_cast<float>(random_tensor({n, cin, h, w}, &rng));
    Tensor dy = tensor_cast<float>(random_tensor(L.output_shape(x.shape()), &rng));
    Tensor y_f, y_r, dx_f, dx_r;
    Conv2d::Cache cf, cr;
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
}

// Grouped small maps (several images per product) and bf16 inputs stay close to fp32.
TEST(Conv2dTest, Bf16PathIsCloseToFp32) {
  ThreadPool pool(2);
  ExecContext fp32(&pool), bf16(&pool);
  bf16.bf16 = true;
  Rng rng(3);
  Conv2d L(16, 24, 3, 1, 1, true);
  L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
  Tensor x = tensor_cast<float>(random_tensor({5, 16, 6, 6}, &rng));
  Tensor y32, y16;
  Conv2d::Cache c32, c16;
  L.forward(fp32, x, &y32, &c32);
  L.forward(bf16, x, &y16, &c16);
  const double d = testing::max_rel_diff(y16, y32);
  EXPECT_LT(d, 2e-2);
  EXPECT_GT(d, 0);  // bf16 really was used
}

// A lowering too large for cache (a 7x7 conv on 32 channels: K = 32*49 = 1568; padded, so it
// does not take the direct path of the unpadded output conv) is done in row tiles, the last one
// partial; fp32 fast path against the direct loops, bf16 close to fp32, in
// the forward and both backward products.
TEST(Conv2dTest, TiledLargeLoweringMatchesReference) {
  ThreadPool pool(2);
  ExecContext fast(&pool), ref(&pool), bf16(&pool);
  ref.fast = false;
  bf16.bf16 = true;
  Rng rng(4);
  Conv2d L(32, 2, 7, 1, 1, true);
  L.W = tensor_cast<float>(random_tensor(L.W.shape(), &rng));
  L.b = tensor_cast<float>(random_tensor(L.b.shape(), &rng));
  Tensor x = tensor_cast<float>(random_tensor({3, 32, 41, 37}, &rng));
  const Shape ys = L.output_shape(x.shape());
  const ConvGeometry geo{32, 41, 37, 7, 1, 1, ys[2], ys[3]};
  const int tile = im2col_tile_rows(geo);
  ASSERT_LT(tile, ys[2]) << "the shape must need several tiles";
  ASSERT_NE(ys[2] % tile, 0) << "the last tile must be partial";
  Tensor dy = tensor_cast<float>(random_tensor(ys, &rng));
  Tensor y[3], dx[3], dW[3], db[3];
  ExecContext* ctxs[3] = {&fast, &ref, &bf16};
  for (int i = 0; i < 3; ++i) {
    Conv2d::Cache c;
    L.dW.zero();
    L.db.zero();
    L.forward(*ctxs[i], x, &y[i], &c);
    L.backward(*ctxs[i], dy, c, &dx[i]);
    dW[i] = L.dW;
    db[i] = L.db;
  }
  EXPECT_LT(testing::max_rel_diff(y[0], y[1]), 1e-5);
  EXPECT_LT(testing::max_rel_diff(dx[0], dx[1]), 1e-5);
  EXPECT_LT(testing::max_rel_diff(dW[0], dW[1]), 1e-5);
  EXPECT_LT(testing::max_rel_diff(db[0], db[1]), 1e-5);
  for (const auto& [a, b] : {std::pair{&y[2], &y[0]}, {&dx[2], &dx[0]}, {&dW[2], &dW[0]}}) {
    const double d = testing::max_rel_diff(*a, *b);
    EXPECT_LT(d, 2e-2);
    EXPECT_GT(d, 0);  // bf16 really was used
  }
}

}  // namespace
}  // namespace transteleop
