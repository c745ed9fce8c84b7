// Test support for the runtime tests: depth frames with a "hand" that crop_hand finds (a flat
// disc facing the camera, nearer than anything else) in an SR300-sized 16-bit frame in mm; the
// Shadow hand's joints and limits.
#pragma once

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "render/shadow_builtin.h"

namespace transteleop::testing {

inline cv::Mat_<uint16_t> disc_frame(cv::Point centre_px, int radius_px, uint16_t depth_mm,
                                     cv::Size size = {640, 480}) {
  cv::Mat_<uint16_t> frame(size, uint16_t(0));
  cv::circle(frame, centre_px, radius_px, cv::Scalar(depth_mm), cv::FILLED);
  return frame;
}

// Frame k of a test sequence: the disc moves right and grows with k, so every frame's crop, and
// so a predictor's output, differs.
inline cv::Mat_<uint16_t> moving_disc_frame(int k, cv::Size size = {640, 480}) {
  return disc_frame({size.width / 2 - 60 + 12 * (k % 10), size.height / 2}, 40 + 3 * (k % 10),
                    uint16_t(300 + 5 * (k % 10)), size);
}

// The Shadow hand's 22 joints and the release's limits, the network's output order.
struct ShadowJoints {
  std::vector<std::string> names = shadow_release_joint_names();
  std::vector<double> lower, upper;
  ShadowJoints() {
    const ReleaseJointLimits l = shadow_release_joint_limits();
    lower.assign(l.lower_rad.data(), l.lower_rad.data() + l.lower_rad.size());
    upper.assign(l.upper_rad.data(), l.upper_rad.data() + l.upper_rad.size());
  }
  int index(const std::string& name) const {
    return int(std::find(names.begin(), names.end(), name) - names.begin());
  }
};

}  // namespace transteleop::testing
