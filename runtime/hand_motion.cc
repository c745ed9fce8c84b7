#include "runtime/hand_motion.h"

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/rng.h"

namespace transteleop {
namespace {

// A digit's four angles: a finger's (MCP flexion, MCP abduction, PIP flexion, DIP flexion), the
// thumb's (CMC flexion, CMC abduction, MCP flexion, IP flexion), in HandDof order.
struct Digit {
  double a, b, c, d;
};

std::array<double, kNumHandDofs> angles(Digit thumb, Digit index, Digit middle, Digit ring,
                                        Digit pinky) {
  return {thumb.a, thumb.b,  thumb.c,  thumb.d,  index.a,  index.b, index.c,
          index.d, middle.a, middle.b, middle.c, middle.d, ring.a,  ring.b,
          ring.c,  ring.d,   pinky.a,  pinky.b,  pinky.c,  pinky.d};
}

// The digit a HandDof belongs to: four DoFs each, thumb first (hand_pose.h order).
int digit_of(int dof) { return dof / 4; }

}  // namespace

const std::array<double, kNumHandDofs>& open_hand_angles_rad() {
  // Fingers slightly flexed and spread, the thumb lifted off the palm: a relaxed open hand.
  static const std::array<double, kNumHandDofs> a =
      angles({0.00, 0.40, 0.10, 0.10}, {0.10, 0.15, 0.10, 0.07}, {0.10, 0.00, 0.10, 0.07},
             {0.10, 0.10, 0.10, 0.07}, {0.10, 0.25, 0.10, 0.07});
  return a;
}

const std::array<double, kNumHandDofs>& fist_angles_rad() {
  // Fingers curled with DIP about 2/3 PIP (a free finger's tendon coupling), the thumb folded
  // over them.
  static const std::array<double, kNumHandDofs> a =
      angles({0.55, 0.40, 0.35, 0.35}, {1.45, -0.05, 1.70, 1.10}, {1.45, 0.00, 1.65, 1.05},
             {1.45, -0.05, 1.65, 1.05}, {1.45, -0.10, 1.60, 1.05});
  return a;
}

void validate_hand_motion(const HandMotionOptions& o) {
  if (!std::isfinite(o.period_s) || o.period_s <= 0.0)
    throw Error(str("hand motion: period_s = ", o.period_s, ", expected a positive number"));
  if (!std::isfinite(o.max_lag_fraction) || o.max_lag_fraction < 0.0 || o.max_lag_fraction >= 1.0)
    throw Error(
        str("hand motion: max_lag_fraction = ", o.max_lag_fraction, ", expected 0 <= f < 1"));
  if (!std::isfinite(o.min_amplitude) || o.min_amplitude <= 0.0 || o.min_amplitude > 1.0)
    throw Error(str("hand motion: min_amplitude = ", o.min_amplitude, ", expected 0 < a <= 1"));
  if (!std::isfinite(o.scale) || o.scale < kMinHandScale || o.scale > kMaxHandScale)
    throw Error(
        str("hand motion: scale = ", o.scale, ", expected ", kMinHandScale, "..", kMaxHandScale));
}

ScriptedHandMotion::ScriptedHandMotion(const HandMotionOptions& options) : options_(options) {
  validate_hand_motion(options_);
  Rng rng(options_.seed);
  for (int d = 0; d < kNumDigits; ++d) {
    lag_s_[d] = rng.uniform(0.0, options_.max_lag_fraction) * options_.period_s;
    amplitude_[d] = options_.min_amplitude >= 1.0 ? 1.0 : rng.uniform(options_.min_amplitude, 1.0);
  }
}

double ScriptedHandMotion::closing(int digit, double t_s) const {
  const double phase = 2.0 * std::numbers::pi * (t_s - lag_s_[digit]) / options_.period_s;
  return amplitude_[digit] * 0.5 * (1.0 - std::cos(phase));
}

HandPose ScriptedHandMotion::pose_at(double t_s) const {
  const std::array<double, kNumHandDofs>& open = open_hand_angles_rad();
  const std::array<double, kNumHandDofs>& fist = fist_angles_rad();
  std::array<double, kNumDigits> s{};
  for (int d = 0; d < kNumDigits; ++d) s[d] = closing(d, t_s);
  HandPose pose;
  for (int i = 0; i < kNumHandDofs; ++i)
    pose.angles_rad[i] = open[i] + s[digit_of(i)] * (fist[i] - open[i]);
  pose.scale = options_.scale;
  return pose;
}

}  // namespace transteleop
