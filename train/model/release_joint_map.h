// The network's joint output map with the Shadow hand's release joint limits
// (render/shadow_builtin.h), the limits every training label lies within.
#pragma once

#include <vector>

#include "nn/net/joint_output.h"
#include "render/shadow_builtin.h"

namespace transteleop {

inline JointOutputMap release_joint_map(JointOutput mode) {
  const ReleaseJointLimits limits = shadow_release_joint_limits();
  const auto& lo = limits.lower_rad;
  const auto& hi = limits.upper_rad;
  return JointOutputMap::with_limits(mode, std::vector<double>(lo.data(), lo.data() + lo.size()),
                                     std::vector<double>(hi.data(), hi.data() + hi.size()));
}

}  // namespace transteleop
