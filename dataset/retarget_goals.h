// From 21 human keypoints to the retargeting goals in the robot's palm frame (docs/paper_facts.md
// section 4: the human keypoints are rescaled to the robot's link lengths in a wrist frame built
// from the palm).
//
//   1. Palm frames. The same rule (hand_mapping.h, PalmFrameMapping) builds a frame H on the
//      human keypoints and a frame R on the robot's mapped points at its neutral configuration
//      (expressed in the palm link): origin at the wrist point, z = mean of the unit directions
//      to the `forward` MCPs (section 4: MCP-middle and MCP-ring), x = the radial direction made
//      orthogonal to z, y = z x x. A human direction u (any input frame) becomes the robot palm
//      direction  R_palm_R * R_input_H^T * u.
//   2. Rescaling, finger by finger, segment by segment: with robot segment lengths L_k = |p_k -
//      p_(k-1)| measured on the robot at its neutral configuration (constant in q when each chain
//      point lies on the axis of the joint that moves the next segment, as on any serial finger)
//      and u_k the unit human bone direction chain[k-1] -> chain[k] in the robot palm frame,
//          offset_0 = 0,   offset_k = offset_(k-1) + L_k u_k,
//      so the goal for chain point k is anchor + offset_k: the human bone directions with the
//      robot's bone lengths, hung from the robot's base point (ChainAnchor).
//   3. Direction goals: the human bone human_from -> human_to, unit, in the robot palm frame.
// Nothing depends on the human's size: only directions of the human input are used.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "dataset/hand_mapping.h"
#include "render/robot_model.h"

namespace transteleop {

using HumanKeypoints = std::array<Eigen::Vector3d, kNumBigHandKeypoints>;  // BigHand order, m

// The frame rule above, on points in any one frame: returns T_input_frame. Throws Error (naming
// `what`) when the points are degenerate: the wrist on a forward point, forward directions that
// cancel, or a radial direction parallel to z (collinear palm points), or a non-finite point.
Eigen::Isometry3d palm_frame_from_points(const Eigen::Vector3d& wrist,
                                         const std::vector<Eigen::Vector3d>& forward,
                                         const Eigen::Vector3d& radial_from,
                                         const Eigen::Vector3d& radial_to, const char* what);

// What the rescaling needs from the robot, measured once (neutral_configuration of the model with
// the mapping's fixed joints at their values).
struct RetargetReference {
  Eigen::VectorXd q_neutral;                 // (n_dof)
  Eigen::Isometry3d T_palm_frame;            // the robot's frame R in palm-link coordinates
  // Per finger: chain point positions at q_neutral in the palm frame, (chain size), and segment
  // lengths L_k, (chain size - 1), metres.
  std::vector<std::vector<Eigen::Vector3d>> chain_points_palm_m;
  std::vector<std::vector<double>> segment_lengths_m;
};
// Throws Error (naming the mapping's source) when a segment length is below 1 mm (two chain
// points on the same spot: the mapping pairs the wrong links) or the robot's palm points are
// degenerate.
RetargetReference measure_retarget_reference(const RobotModel& model, const HandMapping& mapping);

struct FingerGoals {
  std::vector<Eigen::Vector3d> offsets_palm_m;  // (chain size); [0] = 0; goal_k = anchor + [k]
  std::vector<Eigen::Vector3d> directions_palm;  // per DirectionGoalSpec, unit
};
struct RetargetGoals {
  Eigen::Isometry3d T_input_human;  // the human palm frame H in the keypoints' frame
  std::vector<FingerGoals> fingers;  // mapping order
};

// Mirrors left-hand input (mapping.human_side), builds H, rescales. Throws Error when the human
// palm is degenerate or a bone has zero length (coincident keypoints) or a keypoint is not
// finite; the message names the keypoints.
RetargetGoals compute_retarget_goals(const HandMapping& mapping, const RetargetReference& reference,
                                     const HumanKeypoints& human_keypoints_m);
void compute_retarget_goals(const HandMapping& mapping, const RetargetReference& reference,
                            const HumanKeypoints& human_keypoints_m, RetargetGoals* goals);

}  // namespace transteleop
