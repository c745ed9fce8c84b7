// Hand-made predictions for the eval/ tests: the truth is a fixed pose per frame inside the
// release limits, the prediction equals it until a test moves it.
#pragma once

#include <string>
#include <vector>

#include "render/shadow_builtin.h"
#include "train/loop/predict.h"

namespace transteleop {

inline constexpr int kTestJoints = 22;

// Release-order index of a joint by its short name ("FFJ3").
inline int joint_index_of(const std::string& name) {
  const std::vector<std::string> names = shadow_release_joint_names();
  for (int j = 0; j < kTestJoints; ++j)
    if (names[size_t(j)] == "rh_" + name) return j;
  return -1;
}

// frames frames; frame i, joint j at a point strictly inside the release limits that varies
// with i (so frames differ), or at 0 when straight is true (the fingers straight).
inline SplitPredictions exact_predictions(int frames, bool straight = false) {
  SplitPredictions p;
  p.checkpoint = "test.ckpt";
  p.model_kind = "transteleop";
  p.data_dir = "test_data";
  p.split = "test";
  p.frames = frames;
  p.joint_names = shadow_release_joint_names();
  const ReleaseJointLimits limits = shadow_release_joint_limits();
  for (int i = 0; i < frames; ++i)
    for (int j = 0; j < kTestJoints; ++j) {
      const double w = 0.2 + 0.6 * double((i * 7 + j * 3) % 11) / 10.0;
      const double v =
          straight ? 0.0 : limits.lower_rad[j] + w * (limits.upper_rad[j] - limits.lower_rad[j]);
      p.truth.push_back(float(v));
    }
  p.predicted = p.truth;
  return p;
}

}  // namespace transteleop
