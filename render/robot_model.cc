#include "render/robot_model.h"

#include <cmath>

#include "core/error.h"
#include "core/text_match.h"

namespace transteleop {
namespace {

// The candidate nearest to `name` by edit distance, however far: a name typed by the user gets a
// suggestion even when it is far off (e.g. "FFJ3" for "rh_FFJ3").
std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates) {
  const std::string typed(name);
  const std::string* best = nullptr;
  int best_distance = 0;
  for (const std::string& c : candidates) {
    const int d = edit_distance(typed, c);
    if (best == nullptr || d < best_distance) {
      best = &c;
      best_distance = d;
    }
  }
  return best == nullptr ? std::string() : *best;
}

}  // namespace

std::string_view joint_type_name(JointType type) {
  switch (type) {
    case JointType::kFixed:
      return "fixed";
    case JointType::kRevolute:
      return "revolute";
    case JointType::kContinuous:
      return "continuous";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "unknown";
}

RobotModel::RobotModel(Parts parts) : parts_(std::move(parts)) {
  const int n_links = num_links();
  const int n_joints = num_joints();
  TT_CHECK(n_links >= 1, "a robot model needs a root link");
  TT_CHECK(n_joints == n_links - 1, "a tree with ", n_links, " links has ", n_links - 1,
           " joints, got ", n_joints);
  TT_CHECK(parts_.links[0].parent_joint == -1, "links[0] must be the root");
  for (int i = 0; i < n_links; ++i) {
    const RobotLink& l = parts_.links[i];
    TT_CHECK(link_by_name_.emplace(l.name, i).second, "duplicate link name ", l.name);
    TT_CHECK(i == 0 || (l.parent_joint >= 0 && l.parent_joint < n_joints), "link ", l.name);
    for (const LinkVisual& v : l.visuals) TT_CHECK(v.mesh != nullptr, "link ", l.name);
  }
  for (int j = 0; j < n_joints; ++j) {
    const RobotJoint& jt = parts_.joints[j];
    TT_CHECK(joint_by_name_.emplace(jt.name, j).second, "duplicate joint name ", jt.name);
    TT_CHECK(jt.parent_link >= 0 && jt.parent_link < n_links, "joint ", jt.name);
    TT_CHECK(jt.child_link > 0 && jt.child_link < n_links, "joint ", jt.name);
    TT_CHECK(parts_.links[jt.child_link].parent_joint == j, "joint ", jt.name,
             " is not the parent joint of its child link");
    // Topological order: the joint above the parent link (if any) comes earlier.
    TT_CHECK(parts_.links[jt.parent_link].parent_joint < j, "joint ", jt.name,
             " comes before the joint of its parent link");
    TT_CHECK((jt.type == JointType::kFixed) == (jt.dof < 0), "joint ", jt.name);
    TT_CHECK(jt.type == JointType::kFixed || std::abs(jt.axis.norm() - 1.0) < 1e-9, "joint ",
             jt.name, " axis not unit");
  }
  const int n_dofs = num_dofs();
  lower_.resize(n_dofs);
  upper_.resize(n_dofs);
  for (int i = 0; i < n_dofs; ++i) {
    const int j = parts_.dof_joints[i];
    TT_CHECK(j >= 0 && j < n_joints, "dof ", i);
    const RobotJoint& jt = parts_.joints[j];
    TT_CHECK(jt.dof == i && !jt.is_mimic(), "dof ", i, " is not owned by joint ", jt.name);
    lower_[i] = jt.lower;
    upper_[i] = jt.upper;
  }
  for (const RobotJoint& jt : parts_.joints) {
    TT_CHECK(jt.dof < n_dofs, "joint ", jt.name, " refers to dof ", jt.dof);
  }
}

const RobotLink& RobotModel::link(int index) const {
  TT_CHECK(index >= 0 && index < num_links(), "link index ", index, " of ", num_links());
  return parts_.links[index];
}

const RobotJoint& RobotModel::joint(int index) const {
  TT_CHECK(index >= 0 && index < num_joints(), "joint index ", index, " of ", num_joints());
  return parts_.joints[index];
}

std::vector<std::string> RobotModel::dof_names() const {
  std::vector<std::string> names;
  for (int j : parts_.dof_joints) names.push_back(parts_.joints[j].name);
  return names;
}

std::vector<std::string> RobotModel::link_names() const {
  std::vector<std::string> names;
  for (const RobotLink& l : parts_.links) names.push_back(l.name);
  return names;
}

std::vector<std::string> RobotModel::joint_names() const {
  std::vector<std::string> names;
  for (const RobotJoint& j : parts_.joints) names.push_back(j.name);
  return names;
}

int RobotModel::find_link(std::string_view name) const {
  const auto it = link_by_name_.find(name);
  return it == link_by_name_.end() ? -1 : it->second;
}

int RobotModel::find_joint(std::string_view name) const {
  const auto it = joint_by_name_.find(name);
  return it == joint_by_name_.end() ? -1 : it->second;
}

int RobotModel::find_dof(std::string_view joint_name) const {
  const int j = find_joint(joint_name);
  return (j >= 0 && parts_.joints[j].is_actuated()) ? parts_.joints[j].dof : -1;
}

int RobotModel::link_index(std::string_view name) const {
  const int i = find_link(name);
  if (i < 0) {
    throw Error(str("robot '", parts_.name, "' has no link '", name, "'; did you mean '",
                    nearest_name(name, link_names()), "'?"));
  }
  return i;
}

int RobotModel::joint_index(std::string_view name) const {
  const int j = find_joint(name);
  if (j < 0) {
    throw Error(str("robot '", parts_.name, "' has no joint '", name, "'; did you mean '",
                    nearest_name(name, joint_names()), "'?"));
  }
  return j;
}

int RobotModel::dof_index(std::string_view joint_name) const {
  const int j = find_joint(joint_name);
  if (j < 0) {
    throw Error(str("robot '", parts_.name, "' has no actuated joint '", joint_name,
                    "'; did you mean '", nearest_name(joint_name, dof_names()), "'?"));
  }
  const RobotJoint& jt = parts_.joints[j];
  if (jt.type == JointType::kFixed) {
    throw Error(str("joint '", joint_name, "' of robot '", parts_.name,
                    "' is fixed and has no value to set"));
  }
  if (jt.is_mimic()) {
    throw Error(str("joint '", joint_name, "' of robot '", parts_.name, "' mimics '",
                    jt.mimicked_joint, "' and has no value of its own; set '",
                    parts_.joints[dof_joints()[jt.dof]].name, "' instead"));
  }
  return jt.dof;
}

}  // namespace transteleop
