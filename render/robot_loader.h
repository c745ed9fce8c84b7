// The one entry point for robot models: a built-in name or a URDF path.
#pragma once

#include <string>
#include <vector>

#include "render/robot_model.h"
#include "render/urdf_loader.h"

namespace transteleop {

// "builtin:<name>" (see builtin_robot_names()) or a path to a URDF file. Throws Error for an
// unknown built-in name (listing the valid ones) and for every load error of urdf_loader.h.
RobotModel load_robot_model(const std::string& spec, const RobotLoadOptions& options = {});

// The specs of the built-in models, e.g. "builtin:shadow_e_right".
std::vector<std::string> builtin_robot_names();

}  // namespace transteleop
