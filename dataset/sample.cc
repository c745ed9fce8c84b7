#include "dataset/sample.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace transteleop {

const char* pair_origin_name(PairOrigin origin) {
  switch (origin) {
    case PairOrigin::kSynthetic: return "synthetic";
    case PairOrigin::kRecording: return "recording";
  }
  return "unknown";
}

Pair make_empty_pair() {
  Pair pair;
  pair.human_crop = cv::Mat1f(kPairCropSizePx, kPairCropSizePx, 1.0f);
  pair.robot_crop = cv::Mat1f(kPairCropSizePx, kPairCropSizePx, 1.0f);
  for (auto& p : pair.robot_keypoints_px) p.setZero();
  for (auto& p : pair.human_keypoints_camera_m) p.setZero();
  return pair;
}

void check_pair_shape(const Pair& pair) {
  for (const cv::Mat1f* crop : {&pair.human_crop, &pair.robot_crop}) {
    TT_CHECK(crop->rows == kPairCropSizePx && crop->cols == kPairCropSizePx,
             "pair crop is ", crop->rows, "x", crop->cols, ", expected 96x96");
    TT_CHECK(crop->isContinuous(), "pair crop is not a continuous buffer");
  }
  TT_CHECK(pair.frame_name.size() < static_cast<size_t>(kPairFrameNameBytes),
           "frame name '", pair.frame_name, "' is longer than ", kPairFrameNameBytes - 1, " bytes");
}

cv::Mat1f alpha_map(const std::array<Eigen::Vector2f, kPairNumRobotKeypoints>& keypoints_px) {
  constexpr int n = kPairCropSizePx;
  // distanceTransform measures, for every non-zero pixel, the distance to the nearest zero pixel:
  // mark the 135 points with 0, everything else with 1.
  cv::Mat1b marks(n, n, uint8_t{1});
  bool any = false;
  for (const Eigen::Vector2f& p : keypoints_px) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) continue;
    const int u = static_cast<int>(std::lround(p.x()));
    const int v = static_cast<int>(std::lround(p.y()));
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du) {
        marks(std::clamp(v + dv, 0, n - 1), std::clamp(u + du, 0, n - 1)) = 0;
      }
    }
    any = true;
  }
  cv::Mat1f alpha(n, n, 1.0f);
  if (!any) return alpha;
  cv::Mat1f distance_px;
  // DIST_MASK_PRECISE: the exact Euclidean distance transform (not the 3x3/5x5 approximation).
  cv::distanceTransform(marks, distance_px, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  double max_distance_px = 0.0;
  cv::minMaxLoc(distance_px, nullptr, &max_distance_px);
  if (max_distance_px <= 0.0) return alpha;  // every pixel is a keypoint neighbour
  const float max_d = static_cast<float>(max_distance_px);  // exact: it is one of the elements
  for (int v = 0; v < n; ++v)
    for (int u = 0; u < n; ++u) alpha(v, u) = 1.0f - distance_px(v, u) / max_d;
  return alpha;
}

}  // namespace transteleop
