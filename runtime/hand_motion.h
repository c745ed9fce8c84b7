// A scripted human-hand motion for the synthetic depth source: the four fingers and the thumb
// open and close smoothly and periodically between an open hand and a fist. Each digit d
// (thumb, index, middle, ring, pinky) follows
//   s_d(t) = a_d (1 - cos(2 pi (t - lag_d) / period)) / 2          in [0, a_d], a_d <= 1
//   angles_d(t) = open_d + s_d(t) (fist_d - open_d)                 (hand_pose.h angles)
// with its own phase lag lag_d ~ U(0, max_lag_fraction period) and depth of closing
// a_d ~ U(min_amplitude, 1), drawn once from the seed: the same seed gives the same motion.
// Between two poses inside the hand's limits, every pose of the motion is inside them too. The
// wrist frame is the identity (the forearm frame, as the forearm camera sees it).
#pragma once

#include <array>
#include <cstdint>

#include "render/hand_pose.h"

namespace transteleop {

inline constexpr int kNumDigits = 5;  // thumb, index, middle, ring, pinky

struct HandMotionOptions {
  double period_s = 4.0;  // one open -> closed -> open cycle
  uint64_t seed = 1;
  double max_lag_fraction = 0.15;  // of the period
  double min_amplitude = 0.8;      // a fist is reached at 1
  double scale = 1.0;              // the hand's scale (hand_pose.h)
};

// Throws Error naming the field: period not positive, lag fraction outside [0, 1), amplitude
// outside (0, 1], scale outside the hand's range, or a non-finite value.
void validate_hand_motion(const HandMotionOptions& options);

// The two poses the motion moves between (indexed by HandDof, DIP explicit).
const std::array<double, kNumHandDofs>& open_hand_angles_rad();
const std::array<double, kNumHandDofs>& fist_angles_rad();

class ScriptedHandMotion {
 public:
  explicit ScriptedHandMotion(const HandMotionOptions& options);  // validates

  // s_d(t): 0 = open, 1 = fist. digit in [0, kNumDigits).
  double closing(int digit, double t_s) const;
  HandPose pose_at(double t_s) const;

  const HandMotionOptions& options() const { return options_; }
  double lag_s(int digit) const { return lag_s_[digit]; }
  double amplitude(int digit) const { return amplitude_[digit]; }

 private:
  HandMotionOptions options_;
  std::array<double, kNumDigits> lag_s_{};
  std::array<double, kNumDigits> amplitude_{};
};

}  // namespace transteleop
