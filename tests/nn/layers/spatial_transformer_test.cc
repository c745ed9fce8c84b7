// The STN's affine grid and bilinear sampler: gradients to the image and to theta.
#include <gtest/gtest.h>

#include "nn/layers/affine_grid.h"
#include "nn/layers/grid_sample.h"
#include "tests/nn/grad_check.h"

namespace transteleop {
namespace {
using testing::random_tensor;
using testing::TensorD;

TensorD near_identity_theta(int n, Rng* rng) {
  TensorD t({n, 6});
  const double id[6] = {1, 0, 0, 0, 1, 0};
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 6; ++k) t[i * 6 + k] = id[k] + rng->uniform(-0.3, 0.3);
  return t;
}

TEST(AffineGridTest, Gradients) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Rng rng(91);
  AffineGridT<double> L(4, 5);
  TensorD theta = near_identity_theta(2, &rng);
  TensorD r = random_tensor({2, 4, 5, 2}, &rng);
  auto loss = [&] {
    TensorD g;
    L.forward(ctx, theta, &g);
    return testing::dot(g, r);
  };
  TensorD dtheta;
  L.backward(ctx, r, &dtheta);
  EXPECT_GRADIENTS_OK(testing::check_gradients({{"theta", &theta, &dtheta}}, loss, &rng));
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
  TensorD img = random_tensor({N, C, H, W}, &rng);
  TensorD theta = near_identity_theta(N, &rng);
  TensorD r = random_tensor({N, C, H, W}, &rng);
  AffineGridT<double> grid_layer(H, W);
  GridSampleT<double> sampler;
  auto loss = [&] {
    TensorD grid, y;
    GridSampleT<double>::Cache c;
    grid_layer.forward(ctx, theta, &grid);
    sampler.forward(ctx, img, grid, &y, &c);
    return testing::dot(y, r);
  };
  TensorD grid, y, dimg, dgrid, dtheta;
  GridSampleT<double>::Cache c;
  grid_layer.forward(ctx, theta, &grid);
  sampler.forward(ctx, img, grid, &y, &c);
  sampler.backward(ctx, r, c, &dimg, &dgrid);
  grid_layer.backward(ctx, dgrid, &dtheta);
  EXPECT_GRADIENTS_OK(
      testing::check_gradients({{"image", &img, &dimg}, {"theta", &theta, &dtheta}}, loss, &rng));
}

}  // namespace
}  // namespace transteleop
