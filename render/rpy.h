// Roll-pitch-yaw as URDF uses it: R = Rz(yaw) * Ry(pitch) * Rx(roll), i.e. rotate about the fixed
// x axis by roll, then fixed y by pitch, then fixed z by yaw.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace transteleop {

// rpy_rad = (roll, pitch, yaw).
Eigen::Matrix3d rotation_from_rpy(const Eigen::Vector3d& rpy_rad);

// Inverse of rotation_from_rpy with pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi]. At
// pitch = +-pi/2 (gimbal lock) roll is set to 0 and yaw carries the whole rotation about z.
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);

}  // namespace transteleop
