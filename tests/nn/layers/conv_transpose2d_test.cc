#include "nn/layers/conv_transpose2d.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/nn/layer_test.h"
#include "tests/nn/layers/conv_cases.h"

namespace transteleop {
namespace {

struct DeconvCase {
  int cin, cout, k, s, p, op, h, w;
  bool bias;
  int n = 2;

  bool empty_output() const {
    return (h - 1) * s - 2 * p + k + op <= 0 || (w - 1) * s - 2 * p + k + op <= 0;
  }
};

// A random shape: in_channels from min_channels on (cin_choices values), out_channels likewise,
// kernel 1-4, stride 1-2, any padding below the kernel and output padding below the stride,
// maps of 1-9 x 1-8, batch 1-5.
DeconvCase random_deconv(Rng* rng, int min_channels, int cin_choices, int cout_choices) {
  DeconvCase d;
  d.cin = min_channels + int(rng->index(cin_choices));
  d.cout = min_channels + int(rng->index(cout_choices));
  d.k = 1 + int(rng->index(4));
  d.s = 1 + int(rng->index(2));
  d.p = int(rng->index(d.k));
  d.op = int(rng->index(d.s));
  d.h = 1 + int(rng->index(9));
  d.w = 1 + int(rng->index(8));
  d.n = 1 + int(rng->index(5));
  d.bias = rng->bernoulli(0.5);
  return d;
}

TEST(ConvTranspose2dTest, GradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(11);
  for (const DeconvCase& dc :
       {DeconvCase{2, 3, 3, 2, 1, 1, 3, 4, true}, DeconvCase{3, 2, 3, 1, 1, 0, 4, 3, false},
        DeconvCase{2, 2, 4, 2, 1, 0, 3, 3, true}}) {
    ConvTranspose2dT<double> L(dc.cin, dc.cout, dc.k, dc.s, dc.p, dc.op, dc.bias);
    auto lc = testing::conv_case("ConvTranspose2d", L, {2, dc.cin, dc.h, dc.w});
    testing::check_layer_gradients(lc, ctx, &rng);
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
    const DeconvCase dc = random_deconv(&rng, 1, 6, 5);
    if (dc.empty_output()) continue;
    ++compared;
    ConvTranspose2d L(dc.cin, dc.cout, dc.k, dc.s, dc.p, dc.op, dc.bias);
    auto lc = testing::conv_case("ConvTranspose2d", L, {dc.n, dc.cin, dc.h, dc.w});
    testing::check_paths(lc, &rng, {{"reference", &ref}, {"fast", &fast, 1e-5}},
                         "trial " + std::to_string(trial));
  }
  EXPECT_GE(compared, 5);
}

// The oneDNN primitive paths (check_primitive_paths: fp32, bf16, either backward) against the
// direct loops: random odd shapes, output padding, channel counts off the 16-channel blocking,
// 2 and 3 threads.
TEST(ConvTranspose2dTest, PrimitivePathMatchesReference) {
  Rng rng(13);
  int used = 0, compared = 0;
  for (int trial = 0; trial < 12; ++trial) {
    ThreadPool pool(2 + trial % 2);
    const DeconvCase dc = random_deconv(&rng, 16, 25, 25);
    if (dc.empty_output()) continue;
    ++compared;
    ConvTranspose2d L(dc.cin, dc.cout, dc.k, dc.s, dc.p, dc.op, dc.bias);
    ConvTranspose2d::Cache cache;
    const Shape xs{dc.n, dc.cin, dc.h, dc.w};
    auto lc = testing::conv_case("ConvTranspose2d", L, xs, &cache);
    const Shape ys = L.output_shape(xs);
    ConvPrimitiveShape ps;
    ps.transposed = true;
    ps.n = dc.n, ps.in_channels = dc.cin, ps.in_h = dc.h, ps.in_w = dc.w;
    ps.out_channels = dc.cout, ps.out_h = ys[2], ps.out_w = ys[3];
    ps.kernel = dc.k, ps.stride = dc.s, ps.pad = dc.p;
    used += testing::check_primitive_paths(lc, cache.backend, ps, &pool, &rng,
                                           "trial " + std::to_string(trial));
  }
  EXPECT_GE(compared, 8);
  EXPECT_GE(used, compared - 2) << "most trials must take the primitive path";
}

}  // namespace
}  // namespace transteleop
