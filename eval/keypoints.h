// Forward kinematics of a Shadow hand joint vector to the 16 robot keypoints of
// docs/paper_facts.md §4 (render/shadow_builtin.h shadow_keypoint_link_names: rh_wrist, then for
// TH FF MF RF LF the tip, middle and proximal link origins), as dataset/robot_view.cc places them
// for the shards, and the keypoint errors of a predicted against a true joint vector (metric (b)).
// The model is shared read-only; the FK buffers are the caller's (KeypointScratch).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "render/kinematics.h"
#include "render/robot_model.h"

namespace transteleop {

inline constexpr int kNumEvalKeypoints = 16;
using Keypoints = std::array<Eigen::Vector3d, kNumEvalKeypoints>;  // root (forearm) frame, m

struct KeypointScratch {
  Eigen::VectorXd q;  // (n_dof)
  LinkPoses poses;
};

class KeypointModel {
 public:
  // Loads `robot_spec` (builtin:shadow_e_right or a Shadow URDF path); Error when it lacks a
  // joint of the 22 or a keypoint link.
  explicit KeypointModel(const std::string& robot_spec);

  // joints_rad: (22) docs/paper_facts.md §3 order; the wrist joints stay at 0.
  void keypoints(const double* joints_rad, KeypointScratch* scratch, Keypoints* out) const;

  const RobotModel& robot() const { return robot_; }

 private:
  RobotModel robot_;
  std::vector<int> dof_of_joint_;  // (22) coordinate of each release joint in q
  std::vector<int> link_;          // (16) keypoint links
};

// Errors of predicted keypoints against true ones, mm.
struct KeypointErrors {
  double max_axis_mm = 0;        // max over keypoints and x, y, z of |pred - true|
  double max_euclidean_mm = 0;   // max over keypoints of |pred - true|
  double mean_euclidean_mm = 0;  // mean over keypoints of |pred - true|
};
KeypointErrors keypoint_errors(const Keypoints& predicted, const Keypoints& truth);

}  // namespace transteleop
