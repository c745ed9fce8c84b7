#include "eval/keypoints.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "render/joint_values.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"

namespace transteleop {

KeypointModel::KeypointModel(const std::string& robot_spec) : robot_(load_robot_model(robot_spec)) {
  // dof_index and link_index throw an Error naming the closest valid name.
  for (const std::string& joint : shadow_release_joint_names())
    dof_of_joint_.push_back(robot_.dof_index(joint));
  for (const std::string& link : shadow_keypoint_link_names())
    link_.push_back(robot_.link_index(link));
  TT_CHECK(link_.size() == size_t(kNumEvalKeypoints), "keypoint links ", link_.size());
}

void KeypointModel::keypoints(const double* joints_rad, KeypointScratch* scratch,
                              Keypoints* out) const {
  if (scratch->q.size() != robot_.num_dofs()) scratch->q = neutral_configuration(robot_);
  for (size_t j = 0; j < dof_of_joint_.size(); ++j) scratch->q[dof_of_joint_[j]] = joints_rad[j];
  forward_kinematics(robot_, scratch->q, &scratch->poses);
  for (int k = 0; k < kNumEvalKeypoints; ++k)
    (*out)[size_t(k)] = scratch->poses[size_t(link_[size_t(k)])].translation();
}

KeypointErrors keypoint_errors(const Keypoints& predicted, const Keypoints& truth) {
  KeypointErrors e;
  double sum = 0;
  for (int k = 0; k < kNumEvalKeypoints; ++k) {
    const Eigen::Vector3d d_mm = 1000.0 * (predicted[size_t(k)] - truth[size_t(k)]);
    e.max_axis_mm = std::max(e.max_axis_mm, d_mm.cwiseAbs().maxCoeff());
    e.max_euclidean_mm = std::max(e.max_euclidean_mm, d_mm.norm());
    sum += d_mm.norm();
  }
  e.mean_euclidean_mm = sum / kNumEvalKeypoints;
  return e;
}

}  // namespace transteleop
