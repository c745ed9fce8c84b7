// The robot description: kinematic tree, joint limits, visual meshes. Immutable once built and
// shared between threads; the per-thread working data (joint vector, link poses, Jacobians) lives
// with the caller (see kinematics.h), as in pinocchio's (model, data) split.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "render/mesh.h"

namespace transteleop {

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };

// "fixed", "revolute", "continuous", "prismatic" (the URDF spelling).
std::string_view joint_type_name(JointType type);

// One visual of a link: the mesh (metres, scale already applied) placed in the link frame.
struct LinkVisual {
  Eigen::Isometry3d T_link_visual = Eigen::Isometry3d::Identity();
  std::shared_ptr<const TriangleMesh> mesh;  // never null; shared by links using the same file
  std::string source;                        // resolved mesh path, or e.g. "box 0.1 0.02 0.1"
};

struct RobotLink {
  std::string name;
  int parent_joint = -1;  // index into RobotModel::joints(); -1 for the root link
  std::vector<LinkVisual> visuals;
};

struct RobotJoint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;  // indices into RobotModel::links()
  int child_link = -1;
  // The joint frame in the parent link frame (URDF <origin>). The child link frame is the joint
  // frame moved by the joint value: rotated about `axis` (revolute, continuous) or translated
  // along it (prismatic); at value 0 the two coincide.
  Eigen::Isometry3d T_parent_joint = Eigen::Isometry3d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // unit, joint frame; unused when fixed
  // Position limits in rad (revolute) or m (prismatic); -inf..+inf for continuous, 0..0 for fixed.
  double lower = 0.0;
  double upper = 0.0;
  double velocity_limit = 0.0;  // rad/s or m/s; 0 when the URDF gives none
  double effort_limit = 0.0;    // N m or N; 0 when the URDF gives none
  // The joint value is  multiplier * q[dof] + offset.  An actuated joint owns coordinate `dof`
  // with (1, 0); a mimic joint refers to the coordinate of the joint it finally follows, with the
  // URDF multipliers and offsets composed along mimic chains; a fixed joint has dof = -1.
  int dof = -1;
  double multiplier = 1.0;
  double offset = 0.0;
  std::string mimicked_joint;  // the joint named by <mimic joint="...">; "" if not a mimic

  bool is_mimic() const { return !mimicked_joint.empty(); }
  bool is_actuated() const { return dof >= 0 && !is_mimic(); }
};

class RobotModel {
 public:
  // What a loader hands over. Invariants (checked, programmer errors abort):
  // - links[0] is the root; every other link has exactly one parent joint;
  // - joints are in topological order: a joint comes after the joint above its parent link, so
  //   one pass over joints() computes every link pose (forward_kinematics relies on it);
  // - dof_joints[i] is the actuated joint that owns coordinate i; the order is the URDF's.
  struct Parts {
    std::string name;    // <robot name>
    std::string source;  // where it came from: a URDF path or "builtin:..."
    std::vector<RobotLink> links;
    std::vector<RobotJoint> joints;
    std::vector<int> dof_joints;
  };
  explicit RobotModel(Parts parts);

  const std::string& name() const { return parts_.name; }
  const std::string& source() const { return parts_.source; }

  int num_links() const { return static_cast<int>(parts_.links.size()); }
  int num_joints() const { return static_cast<int>(parts_.joints.size()); }
  int num_dofs() const { return static_cast<int>(parts_.dof_joints.size()); }

  const std::vector<RobotLink>& links() const { return parts_.links; }
  const std::vector<RobotJoint>& joints() const { return parts_.joints; }
  const RobotLink& link(int index) const;
  const RobotJoint& joint(int index) const;
  // Joint index owning each coordinate of q, (n_dof), URDF order.
  const std::vector<int>& dof_joints() const { return parts_.dof_joints; }
  const RobotJoint& dof_joint(int dof) const { return joint(dof_joints().at(dof)); }
  std::vector<std::string> dof_names() const;
  std::vector<std::string> link_names() const;
  std::vector<std::string> joint_names() const;

  // Position limits per coordinate, (n_dof): rad or m, +-inf for continuous joints.
  const Eigen::VectorXd& lower_limits() const { return lower_; }
  const Eigen::VectorXd& upper_limits() const { return upper_; }

  // -1 when there is no such name (or, for find_dof, the joint is fixed or a mimic).
  int find_link(std::string_view name) const;
  int find_joint(std::string_view name) const;
  int find_dof(std::string_view joint_name) const;
  // The same lookups for names that come from the user: throw Error naming the closest valid
  // name (and, for dof_index, why a fixed or mimic joint has no coordinate of its own).
  int link_index(std::string_view name) const;
  int joint_index(std::string_view name) const;
  int dof_index(std::string_view joint_name) const;

 private:
  Parts parts_;
  Eigen::VectorXd lower_, upper_;  // (n_dof)
  std::map<std::string, int, std::less<>> link_by_name_;
  std::map<std::string, int, std::less<>> joint_by_name_;
};

}  // namespace transteleop
