#include "render/sensor_noise.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>

#include "core/error.h"

namespace transteleop {
namespace {

CameraIntrinsics intrinsics() { return sr300_depth_intrinsics(); }

// Analytic depth (mm) of the plane n . p = n . p0 seen through every pixel centre (0 where the
// plane is behind the camera), optionally only inside `mask_rect`.
cv::Mat1f plane_depth(const Eigen::Vector3d& p0_m, const Eigen::Vector3d& n, cv::Rect mask_rect) {
  const CameraIntrinsics k = intrinsics();
  cv::Mat1f depth(k.height_px, k.width_px, 0.0f);
  for (int v = mask_rect.y; v < mask_rect.y + mask_rect.height; ++v)
    for (int u = mask_rect.x; u < mask_rect.x + mask_rect.width; ++u) {
      const Eigen::Vector3d d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
      const double z = n.dot(p0_m) / n.dot(d);
      if (z > 0) depth(v, u) = static_cast<float>(1000.0 * z);
    }
  return depth;
}

SensorNoiseOptions only_gaussian() {
  SensorNoiseOptions o;
  o.quantization_mm = 0.0;
  o.edge_dropout_probability = 0.0;
  o.grazing_dropout_probability = 0.0;
  o.holes_mean = 0.0;
  return o;
}

TEST(SensorNoiseTest, SameSeedSameBytesOtherSeedOtherBytes) {
  const cv::Mat1f clean = plane_depth({0, 0, 0.35}, Eigen::Vector3d(0.2, 0.1, -1).normalized(),
                                      cv::Rect(200, 150, 200, 180));
  const SensorNoiseOptions o;  // everything on
  cv::Mat1f a = clean.clone(), b = clean.clone(), c = clean.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{42}, &a);
  std::mt19937_64 rng(42);
  apply_sensor_noise(o, intrinsics(), {0, 0}, &rng, &b);
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{43}, &c);
  EXPECT_EQ(0, std::memcmp(a.data, b.data, a.total() * sizeof(float)));
  EXPECT_GT(cv::countNonZero(a != c), 1000);
  EXPECT_GT(cv::countNonZero(a != clean), 1000);  // it did something
  // Background stays background.
  EXPECT_EQ(a(0, 0), 0.0f);
}

TEST(SensorNoiseTest, GaussianSigmaGrowsQuadraticallyWithDepth) {
  const SensorNoiseOptions o = only_gaussian();
  std::vector<double> measured;
  for (double z_m : {0.3, 0.6, 1.0}) {
    const cv::Mat1f clean = plane_depth({0, 0, z_m}, {0, 0, -1}, cv::Rect(0, 0, 640, 480));
    cv::Mat1f noisy = clean.clone();
    apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{5}, &noisy);
    double sum = 0.0, sum2 = 0.0;
    const int n = noisy.rows * noisy.cols;
    for (int i = 0; i < n; ++i) {
      const double e = noisy(i) - clean(i);
      sum += e;
      sum2 += e * e;
    }
    const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
    const double expected = o.sigma_min_mm + o.sigma_quadratic_mm_per_m2 * z_m * z_m;
    std::printf("z %.1f m: noise mean %.4f mm, sd %.4f mm (model %.4f)\n", z_m, mean, sd, expected);
    EXPECT_NEAR(sd, expected, 0.02 * expected);  // 307200 samples: sd of the sd ~0.13%
    EXPECT_NEAR(mean, 0.0, 0.01 * expected);
    measured.push_back(sd);
  }
  EXPECT_LT(measured[0], measured[1]);
  EXPECT_LT(measured[1], measured[2]);
}

TEST(SensorNoiseTest, QuantizationStepsAreMultiples) {
  SensorNoiseOptions o = only_gaussian();
  o.sigma_min_mm = 0.0;
  o.sigma_quadratic_mm_per_m2 = 0.0;
  o.quantization_mm = 1.0;
  const cv::Mat1f clean = plane_depth({0, 0, 0.4}, Eigen::Vector3d(0.3, 0, -1).normalized(),
                                      cv::Rect(100, 100, 300, 200));
  cv::Mat1f q = clean.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{1}, &q);
  for (int i = 0; i < static_cast<int>(q.total()); ++i) {
    if (clean(i) == 0) continue;
    EXPECT_EQ(q(i), std::round(q(i)));
    EXPECT_LE(std::abs(q(i) - clean(i)), 0.5f + 1e-3f);
  }
  // Disparity quantization: a fixed grid in inverse depth with spacing s / 1e6 per mm, so the
  // depth step is s * z_m^2 (2.88 mm at 0.6 m for s = 8 mm).
  o.quantization_mm = 0.0;
  o.quantization_quadratic_mm_per_m2 = 8.0;
  const cv::Mat1f far = plane_depth({0, 0, 0.6}, Eigen::Vector3d(0.3, 0, -1).normalized(),
                                    cv::Rect(100, 100, 300, 200));
  cv::Mat1f q2 = far.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{1}, &q2);
  std::set<float> levels;
  for (int i = 0; i < static_cast<int>(q2.total()); ++i) {
    if (far(i) == 0) continue;
    const double grid = 1e6 / (q2(i) * o.quantization_quadratic_mm_per_m2);
    EXPECT_NEAR(grid, std::round(grid), 1e-3);
    EXPECT_LE(std::abs(q2(i) - far(i)), 0.5 * 8.0 * std::pow(1e-3 * far(i), 2) * 1.01 + 1e-3);
    levels.insert(q2(i));
  }
  // Neighbouring levels near 600 mm are about 8 * 0.36 = 2.88 mm apart.
  const auto it = levels.lower_bound(600.0f);
  ASSERT_NE(it, levels.end());
  ASSERT_NE(std::next(it), levels.end());
  EXPECT_NEAR(*std::next(it) - *it, 2.88, 0.05);
}

TEST(SensorNoiseTest, EdgeDropoutOnlyNearEdges) {
  // A fronto-parallel square at 400 mm in front of a wall at 700 mm: edges at the square's
  // outline (depth jump) and at the wall's outline (background).
  cv::Mat1f clean = plane_depth({0, 0, 0.7}, {0, 0, -1}, cv::Rect(100, 60, 440, 360));
  for (int v = 180; v < 300; ++v)
    for (int u = 250; u < 400; ++u) clean(v, u) = 400.0f;
  SensorNoiseOptions o = only_gaussian();
  o.edge_dropout_probability = 0.5;
  o.edge_band_px = 2;
  cv::Mat1b edge, grazing;
  sensor_noise_masks(o, intrinsics(), {0, 0}, clean, &edge, &grazing);
  EXPECT_EQ(cv::countNonZero(grazing), 0);  // all fronto-parallel
  // The band: 2 px wide on each side of each jump (Chebyshev distance <= 1 from a jump pixel).
  EXPECT_EQ(edge(180, 300), 255);
  EXPECT_EQ(edge(181, 300), 255);
  EXPECT_EQ(edge(182, 300), 0);
  EXPECT_EQ(edge(179, 300), 255);  // the wall side of the jump
  EXPECT_EQ(edge(178, 300), 255);
  EXPECT_EQ(edge(177, 300), 0);
  EXPECT_EQ(edge(60, 300), 255);   // wall against background
  cv::Mat1f noisy = clean.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{9}, &noisy);
  int dropped = 0, dropped_off_edge = 0;
  for (int i = 0; i < static_cast<int>(clean.total()); ++i)
    if (clean(i) > 0 && noisy(i) == 0) {
      ++dropped;
      dropped_off_edge += edge(i) == 0;
    }
  const int band = cv::countNonZero(edge);
  std::printf("edge band %d px, dropped %d (%.3f)\n", band, dropped, double(dropped) / band);
  EXPECT_EQ(dropped_off_edge, 0);
  EXPECT_NEAR(static_cast<double>(dropped) / band, 0.5, 0.05);
}

TEST(SensorNoiseTest, GrazingSurfacesAreFlaggedAndFrontalOnesAreNot) {
  SensorNoiseOptions o = only_gaussian();
  cv::Mat1b edge, grazing;
  // A plane tilted 80 deg from the optical axis (beyond the 75 deg limit).
  const double tilt = 80.0 * M_PI / 180.0;
  // (A narrow strip: further out the 80 deg plane recedes so fast that neighbouring pixels are
  // more than edge_gap_mm apart and count as discontinuities instead.)
  const cv::Mat1f steep = plane_depth({0, 0, 0.4}, {std::sin(tilt), 0, -std::cos(tilt)},
                                      cv::Rect(300, 200, 30, 80));
  sensor_noise_masks(o, intrinsics(), {0, 0}, steep, &edge, &grazing);
  const int inner = cv::countNonZero(steep(cv::Rect(301, 201, 28, 78)) > 0);
  EXPECT_EQ(inner, 28 * 78);
  EXPECT_GT(cv::countNonZero(grazing), inner * 9 / 10);
  // 45 deg: not grazing.
  const cv::Mat1f tilted = plane_depth({0, 0, 0.4}, Eigen::Vector3d(1, 0, -1).normalized(),
                                       cv::Rect(280, 200, 80, 80));
  sensor_noise_masks(o, intrinsics(), {0, 0}, tilted, &edge, &grazing);
  EXPECT_EQ(cv::countNonZero(grazing), 0);
  // Grazing dropout with probability 1 removes them.
  o.grazing_dropout_probability = 1.0;
  cv::Mat1f noisy = steep.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{3}, &noisy);
  EXPECT_GT(cv::countNonZero(steep) - cv::countNonZero(noisy), inner * 9 / 10);
}

TEST(SensorNoiseTest, HolesAreDiscsOnTheForeground) {
  SensorNoiseOptions o = only_gaussian();
  o.sigma_min_mm = 0.0;
  o.sigma_quadratic_mm_per_m2 = 0.0;
  o.holes_mean = 20.0;
  o.hole_radius_min_px = 3;
  o.hole_radius_max_px = 3;
  const cv::Mat1f clean = plane_depth({0, 0, 0.4}, {0, 0, -1}, cv::Rect(200, 150, 240, 180));
  cv::Mat1f noisy = clean.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{11}, &noisy);
  const int zeroed = cv::countNonZero(clean) - cv::countNonZero(noisy);
  // About 20 discs of 29 px (radius 3), minus overlaps and the parts outside the foreground.
  EXPECT_GT(zeroed, 29 * 8);
  EXPECT_LT(zeroed, 29 * 40);
  o.holes_mean = 0.0;
  cv::Mat1f none = clean.clone();
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{11}, &none);
  EXPECT_EQ(cv::countNonZero(none), cv::countNonZero(clean));
}

TEST(SensorNoiseTest, WindowGetsTheSameNoiseAsTheFullFrame) {
  // With the foreground well inside the window, the window sees the same draws in the same order.
  const cv::Mat1f full = plane_depth({0, 0, 0.35}, Eigen::Vector3d(0.3, -0.2, -1).normalized(),
                                     cv::Rect(250, 180, 120, 90));
  const cv::Rect window(240, 170, 140, 110);
  cv::Mat1f a = full.clone(), b = full(window).clone();
  const SensorNoiseOptions o;
  apply_sensor_noise(o, intrinsics(), {0, 0}, uint64_t{77}, &a);
  apply_sensor_noise(o, intrinsics(), window.tl(), uint64_t{77}, &b);
  EXPECT_EQ(cv::countNonZero(a(window) != b), 0);
}

TEST(SensorNoiseTest, BadOptionsNameTheField) {
  auto expect_field = [](SensorNoiseOptions o, const char* field) {
    try {
      validate_sensor_noise(o);
      ADD_FAILURE() << "expected an Error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  SensorNoiseOptions o;
  o.sigma_min_mm = -1;
  expect_field(o, "sigma_min_mm");
  o = SensorNoiseOptions();
  o.edge_dropout_probability = 1.5;
  expect_field(o, "edge_dropout_probability");
  o = SensorNoiseOptions();
  o.hole_radius_min_px = 5;
  o.hole_radius_max_px = 2;
  expect_field(o, "hole_radius_max_px");
  o = SensorNoiseOptions();
  o.grazing_angle_rad = std::nan("");
  expect_field(o, "grazing_angle_rad");
  cv::Mat1f empty;
  EXPECT_THROW(apply_sensor_noise(SensorNoiseOptions(), intrinsics(), {0, 0}, uint64_t{1}, &empty), Error);
}

}  // namespace
}  // namespace transteleop
