#include "nn/layers/conv2d.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "nn/kernels/gemm.h"
#include "nn/kernels/im2col.h"
#include "nn/kernels/winograd.h"
#include "nn/layers/conv_primitive_layer.h"
#include "tests/nn/layer_test.h"
#include "tests/nn/layers/conv_cases.h"

namespace transteleop {
namespace {

struct ConvCase {
  int cin, cout, k, s, p, h, w;
  bool bias;
};

TEST(Conv2dTest, GradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(1);
  for (const ConvCase& cc :
       {ConvCase{2, 3, 3, 1, 1, 5, 4, true}, ConvCase{3, 2, 3, 2, 1, 7, 6, false},
        ConvCase{1, 2, 7, 1, 0, 8, 9, true}, ConvCase{2, 2, 5, 2, 2, 6, 5, true}}) {
    Conv2dT<double> L(cc.cin, cc.cout, cc.k, cc.s, cc.p, cc.bias);
    auto lc = testing::conv_case("Conv2d", L, {2, cc.cin, cc.h, cc.w});
    testing::check_layer_gradients(lc, ctx, &rng);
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
    auto lc = testing::conv_case("Conv2d", L, {n, cin, h, w});
    testing::check_paths(lc, &rng, {{"reference", &ref}, {"fast", &fast, 1e-5}},
                         "trial " + std::to_string(trial));
  }
}

// The oneDNN primitive paths (check_primitive_paths: fp32, bf16, either backward) against the
// direct loops: random odd shapes and channel counts that are not multiples of the 16-channel
// blocking, 2 and 3 threads (uneven chunks, so primitives of several batch sizes share one
// reordered weight copy).
TEST(Conv2dTest, PrimitivePathMatchesReference) {
  Rng rng(5);
  int used = 0;
  for (int trial = 0; trial < 10; ++trial) {
    ThreadPool pool(2 + trial % 2);
    const int cin = 16 + int(rng.index(25)), cout = 16 + int(rng.index(25));
    const int k = 1 + 2 * int(rng.index(3)), s = 1 + int(rng.index(2)), p = int(rng.index(k));
    const int h = k + int(rng.index(11)), w = k + int(rng.index(12)), n = 1 + int(rng.index(5));
    const bool bias = rng.bernoulli(0.5);
    Conv2d L(cin, cout, k, s, p, bias);
    Conv2d::Cache cache;
    auto lc = testing::conv_case("Conv2d", L, {n, cin, h, w}, &cache);
    const Shape ys = L.output_shape({n, cin, h, w});
    ConvPrimitiveShape ps;
    ps.n = n, ps.in_channels = cin, ps.in_h = h, ps.in_w = w;
    ps.out_channels = cout, ps.out_h = ys[2], ps.out_w = ys[3], ps.kernel = k, ps.stride = s,
    ps.pad = p;
    used += testing::check_primitive_paths(lc, cache.backend, ps, &pool, &rng,
                                           "trial " + std::to_string(trial));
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
    auto lc = testing::conv_case("Conv2d", L, {n, cin, h, w});
    const Shape ys = L.output_shape({n, cin, h, w});
    ConvPrimitiveShape ps;
    ps.n = n - n / pool.num_threads() * (pool.num_threads() - 1);  // the last chunk
    ps.in_channels = cin, ps.in_h = h, ps.in_w = w, ps.out_channels = cout, ps.out_h = ys[2];
    ps.out_w = ys[3], ps.kernel = 3, ps.stride = 1, ps.pad = p, ps.winograd = true;
    const bool is_wino = conv_primitive_is_winograd(ps) || conv2d_uses_our_winograd(wino, L);
    EXPECT_NE(conv_primitive_is_winograd(ps) && conv2d_uses_our_winograd(wino, L), true)
        << "one Winograd at most";
    EXPECT_FALSE(conv2d_uses_our_winograd(direct, L));
    used += is_wino;
    if (conv2d_uses_our_winograd(wino, L)) ++tiles[winograd_tile_for(ys[2], ys[3])];
    const auto runs = testing::check_paths(
        lc, &rng, {{"reference", &ref}, {"Winograd", &wino, 1e-5}, {"direct", &direct, 1e-5}},
        "trial " + std::to_string(trial));
    if (is_wino) {
      EXPECT_GT(testing::max_rel_diff(runs[1].y[0], runs[2].y[0]), 0)
          << "Winograd really was used, trial " << trial;
    }
  }
  EXPECT_GE(used, 9) << "most trials must take the Winograd kernels";
  if (!conv_winograd_available()) {
    EXPECT_GE(tiles[2], 3) << "F(2x2, 3x3) trials";
    EXPECT_GE(tiles[3], 3) << "F(3x3, 3x3) trials";
  }
  std::printf(
      "note: oneDNN ISA %s: %s Winograd kernels checked (ours: %d trials F(2x2, 3x3), %d F(3x3, "
      "3x3))\n",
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
  auto lc = testing::conv_case("Conv2d", L, {6, 32, 8, 8});
  ConvPrimitiveShape ps, whole;
  ps.n = 6, ps.in_channels = 32, ps.in_h = 8, ps.in_w = 8, ps.out_channels = 48, ps.out_h = 6,
  ps.out_w = 6;
  ps.kernel = 3, ps.winograd = true;
  ASSERT_TRUE(whole_batch_call(wino, ps, &whole));
  EXPECT_EQ(whole.omp_threads, 2);
  const auto runs = testing::check_paths(
      lc, &rng, {{"reference", &ref}, {"whole-batch call", &wino, 1e-5}, {"again", &wino, 1e-5}});
  EXPECT_EQ(testing::max_rel_diff(runs[2].y[0], runs[1].y[0]), 0);
  EXPECT_EQ(testing::max_rel_diff(runs[2].dx[0], runs[1].dx[0]), 0);
  for (size_t j = 0; j < runs[1].grads.size(); ++j) {
    EXPECT_EQ(testing::max_rel_diff(runs[2].grads[j], runs[1].grads[j]), 0) << lc.params[j].name;
  }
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
    auto lc = testing::conv_case("Conv2d", L, {n, cin, h, w});
    testing::check_paths(lc, &rng, {{"reference", &ref}, {"fast", &fast, 1e-5}},
                         "trial " + std::to_string(trial));
  }
}

// Grouped small maps (several images per product) and bf16 inputs stay close to fp32, in the
// forward and both backward products.
TEST(Conv2dTest, Bf16PathIsCloseToFp32) {
  ThreadPool pool(2);
  ExecContext fp32(&pool), bf16(&pool);
  bf16.bf16 = true;
  Rng rng(3);
  Conv2d L(16, 24, 3, 1, 1, true);
  auto lc = testing::conv_case("Conv2d", L, {5, 16, 6, 6});
  const auto runs = testing::check_paths(lc, &rng, {{"fp32", &fp32}, {"bf16", &bf16, 2e-2}});
  EXPECT_GT(testing::max_rel_diff(runs[1].y[0], runs[0].y[0]), 0) << "bf16 really was used";
}

// A lowering too large for cache (a 7x7 conv on 32 channels: K = 32*49 = 1568; padded, so it
// does not take the direct path of the unpadded output conv) is done in row tiles, the last one
// partial; fp32 fast path against the direct loops, bf16 close to them, in the forward and both
// backward products.
TEST(Conv2dTest, TiledLargeLoweringMatchesReference) {
  ThreadPool pool(2);
  ExecContext fast(&pool), ref(&pool), bf16(&pool);
  ref.fast = false;
  bf16.bf16 = true;
  Rng rng(4);
  Conv2d L(32, 2, 7, 1, 1, true);
  auto lc = testing::conv_case("Conv2d", L, {3, 32, 41, 37});
  const Shape ys = L.output_shape({3, 32, 41, 37});
  const ConvGeometry geo{32, 41, 37, 7, 1, 1, ys[2], ys[3]};
  const int tile = im2col_tile_rows(geo);
  ASSERT_LT(tile, ys[2]) << "the shape must need several tiles";
  ASSERT_NE(ys[2] % tile, 0) << "the last tile must be partial";
  const auto runs = testing::check_paths(
      lc, &rng, {{"reference", &ref}, {"fast", &fast, 1e-5}, {"bf16", &bf16, 2e-2}});
  // bf16 really was used: in the forward (y) and both backward products (dx, dW).
  EXPECT_GT(testing::max_rel_diff(runs[2].y[0], runs[1].y[0]), 0);
  EXPECT_GT(testing::max_rel_diff(runs[2].dx[0], runs[1].dx[0]), 0);
  EXPECT_GT(testing::max_rel_diff(runs[2].grads[0], runs[1].grads[0]), 0);
}

}  // namespace
}  // namespace transteleop
