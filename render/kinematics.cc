#include "render/kinematics.h"

#include <cmath>

#include "core/error.h"

namespace transteleop {
namespace {

// Rotation by angle about the unit axis a (Rodrigues): R = I + sin(angle) K + (1 - cos(angle)) K^2,
// K the cross-product matrix of a; written out as R = cos I + sin K + (1 - cos) a a^T.
Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& a, double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  const double t = 1.0 - c;
  Eigen::Matrix3d R;
  R << c + t * a.x() * a.x(), t * a.x() * a.y() - s * a.z(), t * a.x() * a.z() + s * a.y(),
      t * a.x() * a.y() + s * a.z(), c + t * a.y() * a.y(), t * a.y() * a.z() - s * a.x(),
      t * a.x() * a.z() - s * a.y(), t * a.y() * a.z() + s * a.x(), c + t * a.z() * a.z();
  return R;
}

// R <- R * Rot(a, angle). For a = +-e_k (the usual URDF axis) only two columns change: with
// (i, j, k) cyclic, Rot(e_k, phi) maps e_i -> c e_i + s e_j and e_j -> -s e_i + c e_j, so
// column i becomes c R_i + s R_j and column j becomes -s R_i + c R_j (s = sin(phi), and
// phi = -angle for -e_k). Other axes take the full product with Rodrigues' matrix.
void rotate_about_axis(const Eigen::Vector3d& a, double angle_rad, Eigen::Matrix3d* R) {
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    if (a[i] != 0.0 || a[j] != 0.0 || std::abs(a[k]) != 1.0) continue;
    const double c = std::cos(angle_rad);
    const double s = a[k] * std::sin(angle_rad);
    const Eigen::Vector3d Ri = R->col(i);
    const Eigen::Vector3d Rj = R->col(j);
    R->col(i) = c * Ri + s * Rj;
    R->col(j) = c * Rj - s * Ri;
    return;
  }
  *R = *R * axis_rotation(a, angle_rad);
}

void check_poses(const RobotModel& model, const LinkPoses& T_root_link, int link) {
  TT_CHECK(static_cast<int>(T_root_link.size()) == model.num_links(), "link poses for ",
           T_root_link.size(), " links, model has ", model.num_links());
  TT_CHECK(link >= 0 && link < model.num_links(), "link index ", link);
}

// Shared walk of point_jacobian and direction_jacobian: `column(joint, a, o)` returns the
// contribution of one moving joint with root-frame axis a and origin o.
template <typename Column>
void accumulate_jacobian(const RobotModel& model, const LinkPoses& T_root_link, int link,
                         Eigen::Matrix3Xd* J, Column column) {
  if (J->cols() != model.num_dofs()) J->resize(3, model.num_dofs());
  J->setZero();
  for (int l = link; model.link(l).parent_joint >= 0;) {
    const RobotJoint& joint = model.joint(model.link(l).parent_joint);
    if (joint.type != JointType::kFixed) {
      // The child link frame is the joint frame moved along or about the axis, so its rotation
      // carries the axis to the root frame and (for rotations) its origin is the joint origin.
      const Eigen::Isometry3d& T_root_child = T_root_link[joint.child_link];
      const Eigen::Vector3d a = T_root_child.linear() * joint.axis;
      J->col(joint.dof) += joint.multiplier * column(joint, a, T_root_child.translation());
    }
    l = joint.parent_link;
  }
}

}  // namespace

void forward_kinematics(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                        LinkPoses* T_root_link) {
  TT_CHECK(q.size() == model.num_dofs(), "q has ", q.size(), " values, model ", model.name(),
           " has ", model.num_dofs(), " joints");
  if (static_cast<int>(T_root_link->size()) != model.num_links()) {
    T_root_link->resize(model.num_links());
  }
  LinkPoses& T = *T_root_link;
  T[0].setIdentity();
  for (const RobotJoint& joint : model.joints()) {
    // T_root_joint = T_root_parent * T_parent_joint:  R = R_p R_o,  t = t_p + R_p t_o.
    const Eigen::Isometry3d& T_root_parent = T[joint.parent_link];
    Eigen::Isometry3d& T_root_child = T[joint.child_link];
    T_root_child.translation() =
        T_root_parent.translation() + T_root_parent.linear() * joint.T_parent_joint.translation();
    Eigen::Matrix3d R = T_root_parent.linear() * joint.T_parent_joint.linear();
    if (joint.type != JointType::kFixed) {
      // Then the joint's own motion M(v).
      const double value = joint.multiplier * q[joint.dof] + joint.offset;
      if (joint.type == JointType::kPrismatic) {
        T_root_child.translation() += R * (value * joint.axis);
      } else {
        rotate_about_axis(joint.axis, value, &R);
      }
    }
    T_root_child.linear() = R;
  }
}

void point_jacobian(const RobotModel& model, const LinkPoses& T_root_link, int link,
                    const Eigen::Vector3d& p_link, Eigen::Matrix3Xd* J) {
  check_poses(model, T_root_link, link);
  const Eigen::Vector3d p_root = T_root_link[link] * p_link;
  accumulate_jacobian(model, T_root_link, link, J,
                      [&](const RobotJoint& joint, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& o) -> Eigen::Vector3d {
                        if (joint.type == JointType::kPrismatic) return a;
                        return a.cross(p_root - o);
                      });
}

void direction_jacobian(const RobotModel& model, const LinkPoses& T_root_link, int link,
                        const Eigen::Vector3d& d_link, Eigen::Matrix3Xd* J) {
  check_poses(model, T_root_link, link);
  const Eigen::Vector3d d_root = T_root_link[link].linear() * d_link;
  accumulate_jacobian(model, T_root_link, link, J,
                      [&](const RobotJoint& joint, const Eigen::Vector3d& a,
                          const Eigen::Vector3d& /*o*/) -> Eigen::Vector3d {
                        if (joint.type == JointType::kPrismatic) return Eigen::Vector3d::Zero();
                        return a.cross(d_root);
                      });
}

void robot_mesh_instances(const RobotModel& model, const LinkPoses& T_root_link,
                          const Eigen::Isometry3d& T_world_root,
                          std::vector<MeshInstance>* instances) {
  TT_CHECK(static_cast<int>(T_root_link.size()) == model.num_links(), "link poses for ",
           T_root_link.size(), " links, model has ", model.num_links());
  instances->clear();
  for (int l = 0; l < model.num_links(); ++l) {
    const Eigen::Isometry3d T_world_link = T_world_root * T_root_link[l];
    for (const LinkVisual& visual : model.link(l).visuals) {
      MeshInstance instance;
      instance.mesh = visual.mesh.get();
      instance.T_world_mesh = (T_world_link * visual.T_link_visual).cast<float>();
      instances->push_back(instance);
    }
  }
}

std::vector<MeshInstance> robot_mesh_instances(const RobotModel& model,
                                               const LinkPoses& T_root_link,
                                               const Eigen::Isometry3d& T_world_root) {
  std::vector<MeshInstance> instances;
  robot_mesh_instances(model, T_root_link, T_world_root, &instances);
  return instances;
}

}  // namespace transteleop
