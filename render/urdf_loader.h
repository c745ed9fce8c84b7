// URDF -> RobotModel through urdfdom: revolute, continuous, prismatic and fixed joints, limits,
// mimic joints, every <visual> (meshes through assimp, primitives tessellated). Collision and
// inertial elements are ignored.
#pragma once

#include <string>
#include <vector>

#include "render/robot_model.h"

namespace transteleop {

struct RobotLoadOptions {
  // Directories searched for package:// URIs (e.g. from --package-path), before the entries of
  // $ROS_PACKAGE_PATH (see package_resolver.h for how a directory matches).
  std::vector<std::string> package_path;
  bool use_ros_package_path = true;
  // False: kinematics only, no mesh file is read and mesh visuals are left out (primitives are
  // still tessellated, they cost nothing).
  bool load_meshes = true;
  int primitive_segments = 24;  // around the axis of cylinders, spheres and capsules
};

// Throws Error with the file name and urdfdom's complaint for malformed XML or an invalid model,
// with the link and every path tried for a mesh that cannot be found, and with the joint for
// unsupported joint types (floating, planar) or bad mimic references.
RobotModel load_urdf_file(const std::string& path, const RobotLoadOptions& options = {});

// The same from URDF text: relative mesh paths start at `urdf_dir`; `source` names the text in
// messages and becomes RobotModel::source().
RobotModel load_urdf_string(const std::string& xml, const std::string& urdf_dir,
                            const std::string& source, const RobotLoadOptions& options = {});

// Names of the <joint> elements directly under <robot>, in document order (urdfdom keeps joints
// in a name-sorted map, so the URDF order of the coordinates is recovered from the text).
std::vector<std::string> urdf_joint_order(const std::string& xml);

}  // namespace transteleop
