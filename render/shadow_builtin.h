// The built-in right Shadow hand E (builtin:shadow_e_right): the kinematics and limits of the
// E3M5 URDF (docs/paper_facts.md sections 3 and 7) with the URDF's own joint and link names, dressed in
// simple geometry of the project's own (boxes, cylinders, spheres sized like the real links), so
// everything runs without third-party meshes. It is generated as URDF text and loaded through the
// same loader as any URDF file.
//
// Also the conventions around the hand that the dataset, IK and evaluation share: the release's
// 22-joint order and limits, and the 16 robot keypoints.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/robot_model.h"

namespace transteleop {

inline constexpr const char* kShadowBuiltinSpec = "builtin:shadow_e_right";

// URDF text of the built-in hand. Root link rh_forearm (the forearm frame: z along the forearm
// towards the fingers, palm facing -y); 24 moving joints: rh_WRJ2, rh_WRJ1 and the 22 finger
// joints.
std::string shadow_e_right_urdf();

// The 22 finger joints in the release order of docs/paper_facts.md section 3:
// FFJ4 FFJ3 FFJ2 FFJ1, LFJ5 LFJ4 LFJ3 LFJ2 LFJ1, MFJ4..MFJ1, RFJ4..RFJ1, THJ5..THJ1,
// with the URDF prefix ("rh_FFJ4", ...).
std::vector<std::string> shadow_release_joint_names();

// The release's limits for that order (rad, (22) each): every J4 +-0.349, LFJ5 0..0.785,
// J3 J2 J1 of FF/MF/RF/LF 0..1.571, THJ5 +-1.047, THJ4 0..1.222, THJ3 +-0.209, THJ2 +-0.524,
// THJ1 0..1.571. Narrower than the URDF's (J3 and THJ1 from -0.262 there, THJ2 +-0.698).
struct ReleaseJointLimits {
  Eigen::VectorXd lower_rad;  // (22)
  Eigen::VectorXd upper_rad;  // (22)
};
ReleaseJointLimits shadow_release_joint_limits();

// A 22-vector in release order -> the model's q (n_dof): the 22 coordinates found by name, every
// other coordinate (the wrist joints) at its neutral value 0. Works for any model with the Shadow
// joint names (built-in or the real URDF); throws Error naming a missing joint.
Eigen::VectorXd shadow_q_from_release(const RobotModel& model,
                                      const Eigen::Ref<const Eigen::VectorXd>& joints_rad);
// The inverse: the model's q -> the 22 release coordinates (wrist values dropped).
Eigen::VectorXd shadow_release_from_q(const RobotModel& model,
                                      const Eigen::Ref<const Eigen::VectorXd>& q);

// The 16 robot keypoints of docs/paper_facts.md section 4, as link frame origins: rh_wrist (the WRJ2
// axis, 34 mm below the palm frame), then for TH FF MF RF LF: tip, middle, proximal. For FF, MF,
// RF, LF: rh_fftip (the fingertip), rh_ffmiddle (the J2 / PIP axis), rh_ffproximal (the J3 / MCP
// axis); for the thumb rh_thtip, rh_thmiddle (THJ2 = THJ3 position, the MCP-like joint),
// rh_thproximal (THJ4 = THJ5 position, the base of the thumb).
std::vector<std::string> shadow_keypoint_link_names();

// The 5 fingertip links in the order TH FF MF RF LF.
std::vector<std::string> shadow_fingertip_link_names();

}  // namespace transteleop
