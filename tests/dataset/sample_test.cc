#include "dataset/sample.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

// The definition of docs/paper_facts.md section 2, spelled out by brute force: 135 points (each
// rounded keypoint and its 8 neighbours, clipped), nearest-point distance for every pixel,
// alpha = 1 - d / max d.
cv::Mat1f reference_alpha(const std::array<Eigen::Vector2f, kPairNumRobotKeypoints>& keypoints) {
  std::vector<Eigen::Vector2d> points;
  for (const auto& k : keypoints)
    for (int dv = -1; dv <= 1; ++dv)
      for (int du = -1; du <= 1; ++du)
        points.emplace_back(std::clamp<double>(std::lround(k.x()) + du, 0, 95),
                            std::clamp<double>(std::lround(k.y()) + dv, 0, 95));
  EXPECT_EQ(points.size(), 135u);
  cv::Mat1f d(96, 96);
  for (int v = 0; v < 96; ++v)
    for (int u = 0; u < 96; ++u) {
      double best = 1e9;
      for (const auto& p : points) best = std::min(best, std::hypot(u - p.x(), v - p.y()));
      d(v, u) = float(best);
    }
  double max_d = 0;
  cv::minMaxLoc(d, nullptr, &max_d);
  return 1.0f - d / float(max_d);
}

TEST(SampleAlphaMap, MatchesTheBruteForceDefinition) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const Pair p = testing::test_pair(seed);
    auto keypoints = p.robot_keypoints_px;
    keypoints[0] = {-4.3f, 50.2f};   // outside the crop: clipped onto the border
    keypoints[1] = {95.6f, 97.0f};
    const cv::Mat1f alpha = alpha_map(keypoints);
    const cv::Mat1f expected = reference_alpha(keypoints);
    ASSERT_EQ(alpha.rows, 96);
    ASSERT_EQ(alpha.cols, 96);
    double max_diff = 0;
    for (int v = 0; v < 96; ++v)
      for (int u = 0; u < 96; ++u) max_diff = std::max(max_diff, double(std::abs(alpha(v, u) - expected(v, u))));
    EXPECT_LT(max_diff, 1e-4) << "seed " << seed;
  }
}

TEST(SampleAlphaMap, KeypointsAndNeighboursAreOneAndTheFarthestPixelIsZero) {
  std::array<Eigen::Vector2f, kPairNumRobotKeypoints> keypoints;
  for (auto& k : keypoints) k = {10.2f, 12.7f};  // all on one pixel (10, 13)
  const cv::Mat1f alpha = alpha_map(keypoints);
  for (int dv = -1; dv <= 1; ++dv)
    for (int du = -1; du <= 1; ++du) EXPECT_FLOAT_EQ(alpha(13 + dv, 10 + du), 1.0f);
  // The farthest pixel from the 3x3 block 9..11 x 12..14 is the corner (95, 95).
  EXPECT_FLOAT_EQ(alpha(95, 95), 0.0f);
  double min_alpha = 1, max_alpha = 0;
  cv::minMaxLoc(alpha, &min_alpha, &max_alpha);
  EXPECT_FLOAT_EQ(float(min_alpha), 0.0f);
  EXPECT_FLOAT_EQ(float(max_alpha), 1.0f);
  EXPECT_GT(alpha(13, 30), alpha(13, 60));  // falls off with distance
}

TEST(SampleAlphaMap, SkipsNonFiniteKeypoints) {
  std::array<Eigen::Vector2f, kPairNumRobotKeypoints> keypoints;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (auto& k : keypoints) k = {nan, 3.0f};
  keypoints[7] = {48.0f, 48.0f};
  const cv::Mat1f alpha = alpha_map(keypoints);
  EXPECT_FLOAT_EQ(alpha(48, 48), 1.0f);
  EXPECT_FLOAT_EQ(alpha(3, 0), alpha(93, 0));  // symmetric about the one keypoint: NaN ones ignored
  for (auto& k : keypoints) k = {nan, nan};
  const cv::Mat1f ones = alpha_map(keypoints);
  EXPECT_EQ(cv::countNonZero(ones != 1.0f), 0);
}

TEST(SamplePair, EmptyPairHasBackgroundCropsOfTheRightShape) {
  const Pair p = make_empty_pair();
  check_pair_shape(p);
  EXPECT_EQ(p.human_crop.rows, kPairCropSizePx);
  EXPECT_EQ(p.robot_crop.cols, kPairCropSizePx);
  EXPECT_EQ(cv::countNonZero(p.human_crop != 1.0f), 0);
  EXPECT_NE(p.human_crop.data, p.robot_crop.data);
  EXPECT_STREQ(pair_origin_name(PairOrigin::kRecording), "recording");
}

TEST(SamplePairDeathTest, WrongCropShapeIsAProgrammerError) {
  Pair p = make_empty_pair();
  p.robot_crop = cv::Mat1f(64, 64, 1.0f);
  EXPECT_DEATH(check_pair_shape(p), "expected 96x96");
}

}  // namespace
}  // namespace transteleop
