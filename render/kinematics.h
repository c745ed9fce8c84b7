// Forward kinematics and Jacobians as free functions of (model, q): the model is shared and
// immutable, the buffers belong to the caller and are reused, so the steady state allocates
// nothing (the IK calls these thousands of times per frame).
//
// q is the actuated joint vector, (n_dof) in RobotModel::dof_joints() order, rad or m.
// Link poses are T_root_link: link coordinates -> root link coordinates, (n_links) in
// RobotModel::links() order.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "render/mesh.h"
#include "render/robot_model.h"

namespace transteleop {

using LinkPoses = std::vector<Eigen::Isometry3d>;  // (n_links) T_root_link

// One pass over the joints in topological order:
//   T_root_child = T_root_parent * T_parent_joint * M(v),  v = multiplier * q[dof] + offset,
// M(v) a rotation by v about the axis (revolute, continuous), a translation by v along it
// (prismatic), identity (fixed). Resizes *T_root_link only when its size is wrong.
void forward_kinematics(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                        LinkPoses* T_root_link);

// Positional Jacobian of a point fixed on `link`: p_root(q) = T_root_link(q) * p_link, and
// J = d p_root / d q, (3, n_dof). For each moving joint on the path from the root to the link,
// with unit axis a and origin o in the root frame (both read from the joint's child link pose),
//   revolute:  J.col(dof) += multiplier * a x (p_root - o),   prismatic: J.col(dof) += multiplier *
//   a,
// so mimic joints add into the column of the coordinate they follow. `T_root_link` must come from
// forward_kinematics at the same q. Resizes *J only when its size is wrong.
void point_jacobian(const RobotModel& model, const LinkPoses& T_root_link, int link,
                    const Eigen::Vector3d& p_link, Eigen::Matrix3Xd* J);

// Jacobian of a direction fixed on `link` (e.g. its z axis, for direction goals): d_root =
// R_root_link * d_link, J = d d_root / d q, (3, n_dof). Revolute joints add multiplier * a x
// d_root; prismatic joints do not turn anything.
void direction_jacobian(const RobotModel& model, const LinkPoses& T_root_link, int link,
                        const Eigen::Vector3d& d_link, Eigen::Matrix3Xd* J);

// What the renderer draws: every visual of every link at T_world_root * T_root_link *
// T_link_visual. The meshes stay owned by the model, which must outlive the instances.
// Clears and refills *instances (no allocation once its capacity suffices).
void robot_mesh_instances(const RobotModel& model, const LinkPoses& T_root_link,
                          const Eigen::Isometry3d& T_world_root,
                          std::vector<MeshInstance>* instances);
std::vector<MeshInstance> robot_mesh_instances(const RobotModel& model,
                                               const LinkPoses& T_root_link,
                                               const Eigen::Isometry3d& T_world_root);

}  // namespace transteleop
