// What the bind skeleton says about the hand's anatomy: the wrist frame (where HandPose's
// T_world_wrist attaches), the palm normal, and the rotation axis of every HandDof.
//
// Wrist frame W (built from joint positions only):
//   origin = the wrist joint;
//   +z     = from the wrist toward the middle-finger MCP (middle-finger-phalanx-proximal);
//   +y     = the palm normal, out of the palm (palmar side), made orthogonal to z;
//   +x     = y x z (for a right hand: toward the little-finger side; for a left: the thumb side).
// Palm normal: with r = index MCP - pinky MCP (toward the thumb side) and f = the wrist->middle
// MCP direction, a right palm faces r x f and a left palm faces f x r (mirror image). The side is
// cross-checked with the thumb, which rests on the palmar side of the palm plane.
//
// Axes (each a unit vector in its joint's bind frame; +angle = right-hand rule; d = the bind
// direction of the bone that the joint moves, from the joint to the next joint in the chain):
//   finger MCP/PIP/DIP flexion: d x n (n = palm normal), so +flexion turns d toward the palm;
//   finger MCP abduction: n made orthogonal to d, signed so that + spreads away from the middle
//     finger (middle finger: toward the thumb); applied before flexion in the parent's frame
//     (a universal joint: the flexion axis turns with the abduction);
//   thumb CMC/MCP/IP flexion: d x p, with p the thumb pad normal: the joint frame's -Y axis
//     (the WebXR convention: -Y points out of the skin on the palmar side; the thumb is pronated,
//     so its pad faces across the palm, not along the palm normal), made orthogonal to d;
//     + turns the thumb toward its pad, across the palm;
//   thumb CMC abduction: +-p, signed so that + lifts the thumb toward the palm normal (palmar
//     abduction); applied before CMC flexion.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>

#include "render/hand_pose.h"
#include "render/human_hand_joints.h"

namespace transteleop {

// One DoF: a rotation of `joint`'s bind frame about `axis_joint` (unit, in that frame).
struct HandDofAxis {
  HumanHandJoint joint = HumanHandJoint::kWrist;
  Eigen::Vector3d axis_joint = Eigen::Vector3d::UnitX();
};

struct HandAnatomy {
  Eigen::Isometry3d T_file_wrist = Eigen::Isometry3d::Identity();  // wrist frame in the file
  Eigen::Vector3d palm_normal_file = Eigen::Vector3d::UnitY();     // unit, out of the palm
  std::array<HandDofAxis, kNumHandDofs> dof_axes;                  // indexed by HandDof
};

// T_file_joint: every joint's bind (rest) transform in the file's coordinates (may carry the
// exporter's tiny non-unit scales). Throws Error (naming `source`) when the skeleton is
// degenerate (coincident joints, a finger along the palm normal), when its handedness disagrees
// with `side`, or when the thumb frames do not follow the WebXR convention.
HandAnatomy derive_hand_anatomy(const std::array<Eigen::Affine3d, kNumHumanHandJoints>& T_file_joint,
                                HandSide side, const std::string& source);

}  // namespace transteleop
