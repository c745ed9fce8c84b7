// The STN's affine grid and bilinear sampler: gradients to the image and to theta.
#include <gtest/gtest.h>

#include <vector>

#include "nn/layers/affine_grid.h"
#include "nn/layers/grid_sample.h"
#include "tests/nn/layer_test.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

// theta: (N, 6), the identity affine map plus uniform noise in [-0.3, 0.3].
TensorD near_identity_theta(const Shape& s, Rng* rng) {
  TensorD t(s);
  const double id[6] = {1, 0, 0, 0, 1, 0};
  for (int i = 0; i < s[0]; ++i)
    for (int k = 0; k < 6; ++k) t[i * 6 + k] = id[k] + rng->uniform(-0.3, 0.3);
  return t;
}

TEST(AffineGridTest, Gradients) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(91);
  AffineGridT<double> L(4, 5);
  testing::LayerCase<double> lc;
  lc.name = "AffineGrid(4, 5)";
  lc.inputs = {{"theta", {2, 6}, near_identity_theta}};
  lc.forward = [&](ExecContext& ctx, const std::vector<TensorD>& x, std::vector<TensorD>* y) {
    y->resize(1);
    L.forward(ctx, x[0], &(*y)[0]);
  };
  lc.backward = [&](ExecContext& ctx, const std::vector<TensorD>& dy, std::vector<TensorD>* dx) {
    L.backward(ctx, dy[0], &(*dx)[0]);
  };
  testing::check_layer_gradients(lc, ctx, &rng);
}

TEST(AffineGridTest, IdentityThetaGivesPixelCentres) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  AffineGridT<double> L(2, 4);
  TensorD theta({1, 6});
  const double id[6] = {1, 0, 0, 0, 1, 0};
  for (int k = 0; k < 6; ++k) theta[k] = id[k];
  TensorD g;
  L.forward(ctx, theta, &g);
  EXPECT_DOUBLE_EQ(g[0], -0.75);  // (2*0 + 1)/4 - 1
  EXPECT_DOUBLE_EQ(g[1], -0.5);   // (2*0 + 1)/2 - 1
  EXPECT_DOUBLE_EQ(g[(1 * 4 + 3) * 2 + 0], 0.75);
}

// Identity theta samples every pixel exactly (align_corners = false maps centres to centres).
TEST(GridSampleTest, IdentityReproducesTheImage) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(92);
  TensorD img = random_tensor({2, 3, 5, 6}, &rng), theta({2, 6}), grid, y;
  for (int n = 0; n < 2; ++n) {
    theta[n * 6 + 0] = 1;
    theta[n * 6 + 4] = 1;
  }
  AffineGridT<double>(5, 6).forward(ctx, theta, &grid);
  GridSampleT<double>::Cache c;
  GridSampleT<double>{}.forward(ctx, img, grid, &y, &c);
  EXPECT_LT(testing::max_rel_diff(y, img), 1e-12);
}

// Through grid + sampler: loss = sum(sample(img, grid(theta)) * r); gradients to img and theta.
// Theta near identity plus a shift keeps some samples outside the image (zero padding).
TEST(GridSampleTest, GradientsToImageAndTheta) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(93);
  const int N = 2, C = 2, H = 5, W = 6;
  AffineGridT<double> grid_layer(H, W);
  GridSampleT<double> sampler;
  TensorD grid, dgrid;
  GridSampleT<double>::Cache c;
  testing::LayerCase<double> lc;
  lc.name = "AffineGrid then GridSample";
  lc.inputs = {{"image", {N, C, H, W}}, {"theta", {N, 6}, near_identity_theta}};
  lc.forward = [&](ExecContext& ctx, const std::vector<TensorD>& x, std::vector<TensorD>* y) {
    y->resize(1);
    grid_layer.forward(ctx, x[1], &grid);
    sampler.forward(ctx, x[0], grid, &(*y)[0], &c);
  };
  lc.backward = [&](ExecContext& ctx, const std::vector<TensorD>& dy, std::vector<TensorD>* dx) {
    sampler.backward(ctx, dy[0], c, &(*dx)[0], &dgrid);
    grid_layer.backward(ctx, dgrid, &(*dx)[1]);
  };
  testing::check_layer_gradients(lc, ctx, &rng);
}

}  // namespace
}  // namespace transteleop
