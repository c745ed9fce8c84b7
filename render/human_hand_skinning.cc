#include "render/human_hand_skinning.h"

#include <Eigen/Geometry>

#include "core/error.h"

namespace transteleop {
namespace {

using Transforms = std::array<Eigen::Affine3d, kNumHumanHandJoints>;

// Posed joint transforms in the world: T_world_j = T_world_wrist * scale * G_j (see the header).
void forward_kinematics(const HumanHandModel& model, const HandPose& pose, Transforms* T_world_joint) {
  check_hand_pose(pose);
  const std::array<double, kNumHandDofs> angles = effective_hand_angles(pose);

  // Per-joint rotation in the joint's bind frame. DoFs are listed flexion before abduction, and
  // each new rotation is multiplied on the left, so a two-DoF joint gets R_abduction * R_flexion:
  // abduction about the parent-fixed axis, flexion about the axis abduction has turned.
  std::array<Eigen::Matrix3d, kNumHumanHandJoints> R_delta;
  R_delta.fill(Eigen::Matrix3d::Identity());
  for (int d = 0; d < kNumHandDofs; ++d) {
    if (angles[d] == 0.0) continue;
    const HandDofAxis& axis = model.dof_axis(static_cast<HandDof>(d));
    Eigen::Matrix3d& R = R_delta[static_cast<int>(axis.joint)];
    R = Eigen::AngleAxisd(angles[d], axis.axis_joint).toRotationMatrix() * R;
  }

  // T_world_root = T_world_wrist * scale: the scale is about the wrist frame's origin.
  Eigen::Affine3d T_world_scaled = Eigen::Affine3d::Identity();
  T_world_scaled.matrix() = pose.T_world_wrist.matrix();
  T_world_scaled.linear() *= pose.scale;
  // Spec order puts parents first, so one pass suffices.
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    const auto joint = static_cast<HumanHandJoint>(j);
    Eigen::Affine3d L = model.T_parent_joint_bind(joint);
    L.linear() = L.linear() * R_delta[j];  // rotation about the joint's own origin
    const auto parent = human_hand_joint_parent(joint);
    (*T_world_joint)[j] = (parent ? (*T_world_joint)[static_cast<int>(*parent)] : T_world_scaled) * L;
  }
}

void write_points(const Transforms& T_world_joint,
                  std::array<Eigen::Vector3d, kNumBigHandKeypoints>* keypoints_world_m,
                  std::array<Eigen::Vector3d, kNumHumanHandJoints>* joints_world_m) {
  if (keypoints_world_m != nullptr) {
    for (int k = 0; k < kNumBigHandKeypoints; ++k) {
      const HumanHandJoint joint = bighand_keypoint_joint(static_cast<BigHandKeypoint>(k));
      (*keypoints_world_m)[k] = T_world_joint[static_cast<int>(joint)].translation();
    }
  }
  if (joints_world_m != nullptr) {
    for (int j = 0; j < kNumHumanHandJoints; ++j) {
      (*joints_world_m)[j] = T_world_joint[j].translation();
    }
  }
}

}  // namespace

void pose_human_hand_keypoints(const HumanHandModel& model, const HandPose& pose,
                               std::array<Eigen::Vector3d, kNumBigHandKeypoints>* keypoints_world_m,
                               std::array<Eigen::Vector3d, kNumHumanHandJoints>* joints_world_m) {
  TT_CHECK(keypoints_world_m != nullptr);
  Transforms T_world_joint;
  forward_kinematics(model, pose, &T_world_joint);
  write_points(T_world_joint, keypoints_world_m, joints_world_m);
}

void pose_human_hand(const HumanHandModel& model, const HandPose& pose, PosedHand* posed) {
  TT_CHECK(posed != nullptr);
  Transforms T_world_joint;
  forward_kinematics(model, pose, &T_world_joint);
  write_points(T_world_joint, &posed->keypoints_world_m, &posed->joints_world_m);

  static_assert(kMaxSkinInfluences == 4, "the blend below is written out for 4 influences");
  // Skinning matrices S_j = T_world_j * B_j^-1 (3x4, float: the vertices are float).
  std::array<Eigen::Matrix<float, 3, 4>, kNumHumanHandJoints> S;
  for (int j = 0; j < kNumHumanHandJoints; ++j) {
    const Eigen::Affine3d M =
        T_world_joint[j] * model.inverse_bind(static_cast<HumanHandJoint>(j));
    S[j] = M.matrix().topRows<3>().cast<float>();
  }

  // v' = (sum_j w_j S_j) [v; 1]: blend the matrices, then transform once. All 4 slots every
  // time (padding has weight 0): branch-free, which is what makes this loop fast.
  const std::vector<Eigen::Vector3f>& bind = model.bind_mesh().vertices;
  const std::vector<VertexSkin>& skin = model.padded_skin();
  const int num_vertices = model.num_vertices();
  posed->mesh.vertices.resize(num_vertices);
  for (int v = 0; v < num_vertices; ++v) {
    const VertexSkin& s = skin[v];
    const Eigen::Matrix<float, 3, 4> M = s[0].weight * S[s[0].joint] + s[1].weight * S[s[1].joint] +
                                         s[2].weight * S[s[2].joint] + s[3].weight * S[s[3].joint];
    posed->mesh.vertices[v] = M.leftCols<3>() * bind[v] + M.col(3);
  }
  if (posed->triangles_source != model.identity_token()) {
    posed->mesh.triangles = model.bind_mesh().triangles;
    posed->triangles_source = model.identity_token();
  }
}

}  // namespace transteleop
