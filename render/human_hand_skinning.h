// Posing the human hand: forward kinematics of the WebXR skeleton from a HandPose, linear blend
// skinning of the mesh, and the 21 BigHand keypoints.
//
//   posed local transform of joint j:  L_j = L_j,bind * R_j,   R_j = prod of its DoF rotations
//     (at an MCP or the thumb CMC: R = R_abduction * R_flexion, human_hand_anatomy.h)
//   global, wrist frame:               G_j = G_parent(j) * L_j   (G_wrist = L_wrist)
//   world:                             T_world_j = T_world_wrist * (scale I) * G_j
//   skinned vertex:                    v' = sum_j w_j * (T_world_j * B_j^-1) * v
// with B_j^-1 the inverse bind matrix and v the bind vertex (wrist frame). At the zero pose
// G_j = G_j,bind, so T_world_j * B_j^-1 = T_world_wrist * scale: the bind mesh, moved rigidly.
//
// Model/data split: the HumanHandModel is immutable and shared; a PosedHand belongs to one thread
// and is reused: after the first call with a given model, posing allocates nothing.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>

#include "render/hand_pose.h"
#include "render/human_hand_joints.h"
#include "render/human_hand_model.h"
#include "render/mesh.h"

namespace transteleop {

struct PosedHand {
  // World frame, metres; triangles are the model's (copied in when this PosedHand last held
  // another model's mesh). Draw it with MeshInstance{&posed.mesh, Identity}.
  TriangleMesh mesh;
  std::array<Eigen::Vector3d, kNumBigHandKeypoints> keypoints_world_m;  // BigHand order
  std::array<Eigen::Vector3d, kNumHumanHandJoints> joints_world_m;      // WebXR joint origins

  // Which model's triangles `mesh` holds (shared token of the model; not for callers).
  std::shared_ptr<const void> triangles_source;
};

// Checks the pose (check_hand_pose: throws Error naming a parameter out of its range), then
// poses joints, keypoints and mesh into *posed.
void pose_human_hand(const HumanHandModel& model, const HandPose& pose, PosedHand* posed);

// Keypoints (and the 25 joint origins, if joints_world_m is not null) without skinning the mesh.
void pose_human_hand_keypoints(
    const HumanHandModel& model, const HandPose& pose,
    std::array<Eigen::Vector3d, kNumBigHandKeypoints>* keypoints_world_m,
    std::array<Eigen::Vector3d, kNumHumanHandJoints>* joints_world_m = nullptr);

}  // namespace transteleop
