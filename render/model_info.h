// What `transteleop model info` prints: a robot model and its link poses at one configuration,
// as JSON.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/robot_model.h"

namespace transteleop {

// {"robot", "source", "root_link", "num_dofs", "dofs": [coordinate names, q order],
//  "joints": [{name, type, parent, child, origin {xyz, rpy}, axis, lower, upper, velocity,
//              effort, mimic {joint, multiplier, offset} (mimic joints only)}],
//  "q": {name: value} (rad or m), "warnings": [...],
//  "links": [{name, parent_joint, num_visuals, position_m, quaternion_wxyz, rpy_rad}]}
// Link poses are T_root_link at q (frames in the root link's frame); rpy is URDF's convention
// (R = Rz(yaw) Ry(pitch) Rx(roll)); infinite limits (continuous joints) are written as null.
std::string model_info_json(const RobotModel& model, const Eigen::VectorXd& q,
                            const std::vector<std::string>& warnings);

}  // namespace transteleop
