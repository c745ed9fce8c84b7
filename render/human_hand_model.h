// The rigged human hand (the WebXR generic-hand glTF from @webxr-input-profiles/assets, MIT):
// mesh, skeleton, skin. Immutable after loading and shared between threads; posing it is
// human_hand_skinning.h.
//
// Everything is re-expressed in the hand's wrist frame W (human_hand_anatomy.h) at load time, so
// the identity wrist pose puts the bind mesh exactly where bind_mesh() says; T_file_wrist() says
// where that frame was in the file (glTF: metres, +Y up).
//
// The file stores every joint as a sibling node under the armature (each node's transform is the
// joint's pose in the armature frame, as WebXR reports joint poses); the kinematic tree is the
// WebXR spec's (human_hand_joint_parent), not the node tree. Bind transforms are the nodes' global
// transforms (product of node transforms from the scene root, so nested exports work too).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "render/hand_pose.h"
#include "render/human_hand_anatomy.h"
#include "render/human_hand_joints.h"
#include "render/mesh.h"

namespace transteleop {

// One (joint, weight) pair of a vertex's skin; a vertex's weights sum to 1.
struct SkinInfluence {
  int joint = 0;  // HumanHandJoint index
  float weight = 0.0f;
};

// At most 4 joints per vertex (glTF JOINTS_0; assimp's LimitBoneWeights keeps the 4 largest of
// anything more). Skinning runs over all 4 slots, unused ones weight 0, so the inner loop has no
// data-dependent branch (twice as fast as a variable-length loop here).
inline constexpr int kMaxSkinInfluences = 4;
using VertexSkin = std::array<SkinInfluence, kMaxSkinInfluences>;

// <TT_ASSET_CACHE>/generic-hand/{right,left}.glb (fetched by scripts/setup.sh).
std::string default_human_hand_path(HandSide side);

class HumanHandModel {
 public:
  // Reads a skinned glTF/GLB (or any skinned file assimp reads) whose skeleton has the 25 WebXR
  // joint names. Throws Error naming the file when it is missing (hint: scripts/setup.sh), has no
  // skinned mesh, lacks joints (all missing names listed), has bones that are not WebXR joints,
  // a vertex without weights, or a skeleton whose handedness is not `side`.
  static HumanHandModel load(const std::string& path, HandSide side);

  HandSide side() const { return side_; }
  const std::string& source_path() const { return source_path_; }

  // Bind-pose mesh in the wrist frame, metres.
  const TriangleMesh& bind_mesh() const { return bind_mesh_; }
  int num_vertices() const { return static_cast<int>(bind_mesh_.vertices.size()); }

  // The skin of vertex v: its nonzero weights (1..4 of them, summing to 1).
  std::span<const SkinInfluence> influences(int vertex) const {
    return {skin_[vertex].data(), static_cast<size_t>(num_influences_[vertex])};
  }
  // The same, padded to kMaxSkinInfluences with weight-0 entries (joint 0): (V) entries.
  const std::vector<VertexSkin>& padded_skin() const { return skin_; }

  // Bind (rest) transform of a joint in the wrist frame (near-rigid: the exporter's scales are
  // 1 +- 1e-7, kept as they are so the bind pose reproduces the file exactly).
  const Eigen::Affine3d& T_wrist_joint_bind(HumanHandJoint joint) const {
    return T_wrist_joint_bind_[static_cast<int>(joint)];
  }
  // Bind transform relative to the spec parent (identity-parent for the wrist: = T_wrist_joint).
  const Eigen::Affine3d& T_parent_joint_bind(HumanHandJoint joint) const {
    return T_parent_joint_bind_[static_cast<int>(joint)];
  }
  // Inverse bind matrix (aiBone::mOffsetMatrix = glTF inverseBindMatrices), re-expressed to map
  // wrist-frame mesh points into the joint frame: T_joint_wrist at bind. Joints that are not
  // bones of the skin get the inverse of their bind transform.
  const Eigen::Affine3d& inverse_bind(HumanHandJoint joint) const {
    return inverse_bind_[static_cast<int>(joint)];
  }

  const Eigen::Isometry3d& T_file_wrist() const { return anatomy_.T_file_wrist; }
  // Unit palm normal (out of the palm) in the wrist frame: +y by construction of the frame.
  Eigen::Vector3d palm_normal_wrist() const {
    return anatomy_.T_file_wrist.linear().transpose() * anatomy_.palm_normal_file;
  }
  const HandDofAxis& dof_axis(HandDof dof) const {
    return anatomy_.dof_axes[static_cast<int>(dof)];
  }

  // Identifies this model's data (shared by its copies), so a PosedHand knows whose triangles it
  // holds; a shared_ptr, so the address cannot be reused while anyone still holds it.
  const std::shared_ptr<const void>& identity_token() const { return identity_token_; }

 private:
  HumanHandModel() = default;

  HandSide side_ = HandSide::kRight;
  std::string source_path_;
  TriangleMesh bind_mesh_;
  std::vector<VertexSkin> skin_;          // (V) nonzero influences first, then weight-0 padding
  std::vector<uint8_t> num_influences_;   // (V) nonzero influences of each vertex
  std::array<Eigen::Affine3d, kNumHumanHandJoints> T_wrist_joint_bind_;
  std::array<Eigen::Affine3d, kNumHumanHandJoints> T_parent_joint_bind_;
  std::array<Eigen::Affine3d, kNumHumanHandJoints> inverse_bind_;
  HandAnatomy anatomy_;
  std::shared_ptr<const void> identity_token_;
};

}  // namespace transteleop
