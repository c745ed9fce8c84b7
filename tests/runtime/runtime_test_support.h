// Test support for the runtime tests: depth frames with a "hand" that crop_hand finds (a flat
// disc facing the camera, nearer than anything else) in an SR300-sized 16-bit frame in mm; the
// Shadow hand's joints and limits; a simple deterministic predictor standing in for the network.
#pragma once

#include <algorithm>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "render/shadow_builtin.h"
#include "runtime/hand_pipeline.h"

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

// The stand-in network: with c the fraction of the (S, S) crop that is foreground (< +1) and
// the mean normalized depth m of that foreground, joint j = lower + (upper - lower) *
// clamp(c (0.5 + 0.05 j) + 0.1 m, 0, 1); so J1 (listed after J2) tends to exceed J2 and the
// coupling has work to do.
inline void coverage_joints(const float* input, int size_px, const ShadowJoints& joints,
                            float* out) {
  int n = 0;
  double sum = 0.0;
  for (int i = 0; i < size_px * size_px; ++i)
    if (input[i] < 1.0f) ++n, sum += input[i];
  const double c = double(n) / double(size_px * size_px);
  const double m = n ? sum / n : 0.0;
  for (size_t j = 0; j < joints.names.size(); ++j) {
    const double u = std::clamp(c * (0.5 + 0.05 * double(j)) + 0.1 * m, 0.0, 1.0);
    out[j] = float(joints.lower[j] + (joints.upper[j] - joints.lower[j]) * u);
  }
}

// A HandPredictor on coverage_joints; after each call, on_call(call index, joints) may change
// the output, throw, or advance a manual clock (a known inference time).
inline HandPredictor coverage_predictor(
    std::function<void(int64_t call, float* joints)> on_call = {}) {
  const ShadowJoints joints;
  auto calls = std::make_shared<int64_t>(0);
  HandPredictor p;
  p.joint_names = joints.names;
  p.lower_rad = joints.lower;
  p.upper_rad = joints.upper;
  p.input_size_px = 96;
  p.predict = [joints, calls, on_call](const float* input, float* out) {
    coverage_joints(input, 96, joints, out);
    if (on_call) on_call((*calls)++, out);
  };
  return p;
}

}  // namespace transteleop::testing
