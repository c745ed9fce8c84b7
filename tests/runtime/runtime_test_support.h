// Test support for the runtime tests: the Shadow hand's joints and limits.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "render/shadow_builtin.h"

namespace transteleop::testing {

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
