// Joint vectors from the outside world: "NAME=VALUE,..." assignments, the neutral configuration,
// and limit enforcement (clamp with warnings, or reject in strict mode).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "render/robot_model.h"

namespace transteleop {

// Every coordinate at 0, clamped into its limits (a joint whose range excludes 0 sits at the
// nearer limit). (n_dof)
Eigen::VectorXd neutral_configuration(const RobotModel& model);

enum class LimitMode {
  kClamp,   // values outside the limits are clamped, each with a warning
  kStrict,  // a value outside the limits throws Error naming the joint, the value and the limits
};

// Enforces the position limits on *q (n_dof, rad or m). Returns the warnings (one per clamped
// coordinate, empty when all values are inside). Values within 1e-9 of a limit count as inside
// and are left as they are. A non-finite value throws in both modes: it cannot be clamped
// meaningfully. Mimic joints follow their coordinate and are not checked separately.
std::vector<std::string> enforce_joint_limits(const RobotModel& model, LimitMode mode,
                                              Eigen::VectorXd* q);

struct JointAssignment {
  std::string joint;
  double value;  // rad or m
};

// "rh_FFJ3=0.5,rh_FFJ2=0.2" -> {{"rh_FFJ3", 0.5}, {"rh_FFJ2", 0.2}}; spaces around names and
// values are allowed, empty items are skipped. Throws Error for an item without '=' or with a
// value that is not a number.
std::vector<JointAssignment> parse_joint_assignments(std::string_view text);

// neutral_configuration(model) with the assigned coordinates overwritten. An unknown joint name
// throws Error naming the closest valid one; fixed and mimic joints are rejected with the reason.
// Limits are not enforced here (see enforce_joint_limits).
Eigen::VectorXd joint_vector_from_assignments(const RobotModel& model,
                                              const std::vector<JointAssignment>& assignments);

}  // namespace transteleop
