// How a robot hand stands in for the human hand in retargeting: which robot point each BigHand
// keypoint becomes, how the palm frame is built, which goals pull on which links with what
// weight, which joints are held fixed, coupled or limited more tightly than the URDF, the
// collision capsules, and the order of the output joint vector. One YAML file per robot hand
// (configs/robots/*.yaml; the schema is docs/new_robot_hand.md), validated against the loaded
// RobotModel: every link and joint name is checked where it is read, and an unknown name throws
// Error naming the file, the key and the closest valid name.
//
// Everything here is indices into the RobotModel the mapping was loaded against; use the mapping
// only with that model (or one with the same names and tree, e.g. the built-in Shadow hand and
// the real E3M5 URDF).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "render/human_hand_joints.h"
#include "render/robot_model.h"

namespace transteleop {

// "Wrist", "TMCP", ... "PTIP" (bighand_keypoint_name) -> keypoint; Error naming `where` and the
// closest valid name otherwise.
BigHandKeypoint bighand_keypoint_from_name(const std::string& name, const std::string& where);

// A point fixed on a robot link.
struct RobotPoint {
  int link = -1;                                        // RobotModel::links() index
  Eigen::Vector3d point_link = Eigen::Vector3d::Zero();  // link frame, metres
};

// Where a finger's rescaled goals hang from (see retarget_goals.h):
//   kMoving: from the robot's chain base point at the current joint values (goal = base(q) +
//            offset). Right for every finger whose base point sits on its first joint's axis (it
//            does not move then, and the two modes agree) and for a base that moves with a
//            palm joint (the Shadow's little finger on LFJ5): the palm joint is then chosen by
//            the finger's directions instead of being pulled to the neutral knuckle position.
//   kFixed:  from the base point at the neutral configuration (a fixed target).
enum class ChainAnchor { kMoving, kFixed };

// A position goal on chain point `chain_index` (the robot point paired with chain[chain_index]).
struct PositionGoalSpec {
  int chain_index = 0;
  double weight = 1.0;  // residual = weight * (p_robot - p_goal), metres
};

// A direction goal: the robot link's axis (unit, link frame) should point along the human bone
// human_from -> human_to (in the palm frame).
struct DirectionGoalSpec {
  int link = -1;
  Eigen::Vector3d axis_link = Eigen::Vector3d::UnitZ();  // unit
  BigHandKeypoint human_from = BigHandKeypoint::kWrist;
  BigHandKeypoint human_to = BigHandKeypoint::kWrist;
  double weight = 0.1;  // residual = weight * (d_robot - d_goal), unitless
};

struct FingerMapping {
  std::string name;                      // the YAML key: "thumb", "index", ...
  std::vector<BigHandKeypoint> chain;    // human keypoints, base (MCP) to tip, >= 2
  std::vector<RobotPoint> robot_chain;   // the robot points paired with chain, same size
  ChainAnchor anchor = ChainAnchor::kMoving;
  std::vector<PositionGoalSpec> position_goals;    // chain_index >= 1 (the base is the anchor)
  std::vector<DirectionGoalSpec> direction_goals;
  int tip_index() const { return static_cast<int>(chain.size()) - 1; }
};

// The palm ("wrist") frame rule, applied the same way to the human keypoints and to the robot at
// its neutral configuration (retarget_goals.h: palm_frame_from_points):
//   origin = wrist;  z = mean of the unit directions wrist -> each `forward` point;
//   x = radial_to - radial_from made orthogonal to z;  y = z x x.
// For a right hand with radial = (RMCP -> IMCP): x toward the thumb side, y out of the back of
// the hand, z toward the fingers (the Shadow palm frame's own axes).
struct PalmFrameMapping {
  BigHandKeypoint wrist = BigHandKeypoint::kWrist;
  std::vector<BigHandKeypoint> forward;  // >= 1
  BigHandKeypoint radial_from = BigHandKeypoint::kRMCP;
  BigHandKeypoint radial_to = BigHandKeypoint::kIMCP;
};

// value(lower_dof) <= value(upper_dof), enforced exactly by the solver (retarget_solver.h: an
// active constraint ties the two joints). A joint can be in one coupling only.
struct JointCoupling {
  int lower_dof = -1;  // e.g. rh_FFJ1
  int upper_dof = -1;  // e.g. rh_FFJ2
};

// A capsule: the points within radius_m of the segment a_link..b_link on `link`.
struct CollisionCapsule {
  std::string name;
  int link = -1;
  Eigen::Vector3d a_link = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_link = Eigen::Vector3d::Zero();
  double radius_m = 0.0;
  int group = 0;  // index into HandMapping::collision.groups; pairs of different groups collide
};

enum class CollisionMode {
  kOff,            // never
  kWhenColliding,  // solve without; if the solution has a capsule gap < 0, solve again with it
  kAlways,         // the penalty is in every solve
};

struct CollisionSettings {
  CollisionMode mode = CollisionMode::kWhenColliding;
  // Penalty per capsule pair: weight * max(0, margin_m - gap)^2, gap = distance between the
  // capsule surfaces (segment distance - r_a - r_b), metres. The residual is
  // sqrt(weight) * max(0, margin_m - gap).
  double weight = 10.0;
  double margin_m = 0.002;
  std::vector<std::string> groups;  // group names in order of first use
  std::vector<CollisionCapsule> capsules;
  // The capsule pairs that are checked: (i, j), i < j, capsules i and j in different groups.
  std::vector<std::pair<int, int>> pairs;
  // The same pairs by group pair (ga < gb): indices into `pairs`. The solver has one residual per
  // group pair (retarget_cost.h).
  struct GroupPair {
    int group_a = 0, group_b = 0;
    std::vector<int> pairs;
  };
  std::vector<GroupPair> group_pairs;
};

struct FixedJoint {
  int dof = -1;
  double value = 0.0;  // rad or m
};

struct HandMapping {
  std::string source;   // the file (or origin) the mapping came from, for messages
  std::string robot;    // the robot spec it was written for ("builtin:shadow_e_right"); informational
  HandSide human_side = HandSide::kRight;  // left-hand keypoints are mirrored (x -> -x) first
  int palm_link = -1;   // the frame the goals and the solution's points are expressed in
  // The robot point of every BigHand keypoint that the mapping uses (indexed by BigHandKeypoint;
  // link -1 where a keypoint is not mapped).
  std::vector<RobotPoint> keypoints;  // (21)
  PalmFrameMapping palm_frame;
  std::vector<FingerMapping> fingers;
  std::vector<FixedJoint> fixed_joints;  // not optimized; held at their value
  // Position limits the solver uses, (n_dof): the model's, with the mapping's joint_limits
  // overrides applied (e.g. the release limits of the Shadow hand, narrower than the URDF's).
  Eigen::VectorXd lower_limits, upper_limits;
  std::vector<JointCoupling> couplings;
  CollisionSettings collision;
  std::vector<std::string> output_joint_names;  // order of RetargetResult::joints
  std::vector<int> output_dofs;                 // the same joints as q indices
};

// Reads a mapping (schema: docs/new_robot_hand.md) and checks it against `model`. Throws Error
// naming the file, the section, the key and what was expected: unknown keys and unknown link,
// joint or keypoint names (with the closest valid name), fixed or mimic joints where an actuated
// one is needed, a chain shorter than 2 or a keypoint used by two fingers, negative weights, a
// zero axis, limits outside the model's or inverted, a capsule with a negative radius.
HandMapping load_hand_mapping(const std::string& path, const RobotModel& model);
// The same from text (tests, embedded configs); `origin` names it in errors.
HandMapping parse_hand_mapping(const std::string& yaml_text, const std::string& origin,
                               const RobotModel& model);
HandMapping read_hand_mapping(ConfigReader reader, const RobotModel& model);

// <source dir>/configs/robots/shadow_e_right.yaml: the mapping shipped for builtin:shadow_e_right
// (and the real E3M5 URDF, whose link and joint names are the same). `source_dir` is the
// repository root.
std::string shadow_mapping_path(const std::string& source_dir);

}  // namespace transteleop
