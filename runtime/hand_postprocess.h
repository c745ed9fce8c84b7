// From the network's joint angles to a command the Shadow hand can execute, one prediction at a
// time (configs/runtime/hand.yaml, section `postprocess`). For each prediction x (J, rad) taken
// at capture time t:
//   1. One-Euro filter per joint (Casiez et al., CHI 2012): a low-pass whose cutoff rises with the
//      joint's speed, so a still hand is smoothed hard and a moving one follows with little lag:
//        dt = t - t_prev,  alpha(f) = 1 / (1 + 1 / (2 pi f dt))
//        dx = (x - xhat_prev) / dt,  dxhat = dxhat_prev + alpha(d_cutoff) (dx - dxhat_prev)
//        f = min_cutoff + beta |dxhat|,  xhat = xhat_prev + alpha(f) (x - xhat_prev)
//      (the first prediction passes unchanged, with dxhat = 0);
//   2. clamp to the joint limits [lower, upper];
//   3. the J1/J2 coupling of the hardware (docs/paper_facts.md section 3): one motor drives
//      J0 = J1 + J2 of each finger and the tendons keep J1 <= J2, so a pair with J1 > J2 is set
//      to J1 = J2 = J0 / 2, which keeps the commanded J0; then clamped again (a no-op when J1 and
//      J2 share their limits, as on the Shadow hand);
//   4. the change cap: each joint moves at most max_step_rad from the last command (none for
//      the first command).
// Steps 2-4 keep a command that satisfies the limits and the coupling satisfying them: the cap
// clamps each joint between the last command and the target, and J1 <= J2 holds for both.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/config_reader.h"

namespace transteleop {

struct OneEuroOptions {
  bool enabled = true;
  double min_cutoff_hz = 1.0;  // the cutoff of a still joint
  double beta = 0.5;           // cutoff increase per rad/s of filtered speed (Hz s / rad)
  double d_cutoff_hz = 1.0;    // the cutoff of the speed estimate
};

struct HandPostprocessConfig {
  OneEuroOptions one_euro{};
  bool coupling = true;
  // (J1, J2) joint names of each coupled finger; the default is the Shadow hand's four fingers.
  std::vector<std::pair<std::string, std::string>> coupled_j1_j2 = {{"rh_FFJ1", "rh_FFJ2"},
                                                                    {"rh_MFJ1", "rh_MFJ2"},
                                                                    {"rh_RFJ1", "rh_RFJ2"},
                                                                    {"rh_LFJ1", "rh_LFJ2"}};
  double max_step_rad = 0.2;  // per command; 0 = no cap
};

// Throws Error naming the field: cutoffs not positive, beta or the cap negative, a non-finite
// value, a coupled pair naming one joint twice.
void validate_hand_postprocess(const HandPostprocessConfig& config);

// Reads the `postprocess` section (strict: unknown keys are rejected with the closest valid key):
//   one_euro: {enabled, min_cutoff_hz, beta, d_cutoff_hz}
//   coupling: {enabled, pairs: [[J1, J2], ...]}
//   max_step_rad
HandPostprocessConfig read_hand_postprocess_config(ConfigReader section);

// The One-Euro filter of one signal (see above).
class OneEuroFilter {
 public:
  explicit OneEuroFilter(const OneEuroOptions& options = {}) : options_(options) {}
  // The filtered value of x sampled dt_s (> 0) after the previous sample.
  double filter(double x, double dt_s);
  void reset() { initialized_ = false; }
  double speed() const { return dx_hat_; }  // the filtered derivative, units of x per second

 private:
  OneEuroOptions options_;
  bool initialized_ = false;
  double x_hat_ = 0.0, dx_hat_ = 0.0;
};

class HandPostprocess {
 public:
  // joint_names, lower_rad, upper_rad: the network's J joints, in its output order. Throws Error
  // when the sizes differ, a limit is not finite or lower > upper, or a coupled joint is not
  // among the names (naming the closest one); validates the config.
  HandPostprocess(const HandPostprocessConfig& config, std::vector<std::string> joint_names,
                  std::vector<double> lower_rad, std::vector<double> upper_rad);

  // Turns the prediction raw_rad (J) taken at capture time time_s into the command (J) and
  // keeps it as the last command. False, with nothing changed, when a value is not finite or
  // time_s is not after the previous prediction's. Allocates nothing.
  bool process(const float* raw_rad, double time_s);

  bool has_command() const { return has_command_; }
  const std::vector<double>& command_rad() const { return command_; }  // (J), the last command
  void reset();  // forget the filters' state and the last command

  int joints() const { return int(names_.size()); }
  const std::vector<std::string>& joint_names() const { return names_; }
  const std::vector<double>& lower_rad() const { return lower_; }
  const std::vector<double>& upper_rad() const { return upper_; }
  // (J1, J2) joint indices of the coupled fingers.
  const std::vector<std::pair<int, int>>& coupled_indices() const { return coupled_; }

 private:
  void clamp_to_limits(std::vector<double>* q) const;

  HandPostprocessConfig config_;
  std::vector<std::string> names_;
  std::vector<double> lower_, upper_;
  std::vector<std::pair<int, int>> coupled_;
  std::vector<OneEuroFilter> filters_;  // (J)
  std::vector<double> target_;          // (J) scratch
  std::vector<double> command_;         // (J)
  bool has_command_ = false;
  bool has_time_ = false;
  double last_time_s_ = 0.0;
};

}  // namespace transteleop
