#include "dataset/retarget_goals.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "render/joint_values.h"
#include "render/kinematics.h"

namespace transteleop {
namespace {

// Tolerances of the degeneracy checks: palm points are centimetres apart, so 1 mm / a few degrees
// of separation are far below anything a real hand gives.
constexpr double kMinDistance_m = 1e-4;
constexpr double kMinSegment_m = 1e-3;

Eigen::Vector3d unit_or_throw(const Eigen::Vector3d& v, const char* what, const std::string& which) {
  const double n = v.norm();
  if (!(n > kMinDistance_m)) {
    throw Error(str(what, ": ", which, " has length ", n, " m (expected a bone or palm direction of ",
                    "at least ", kMinDistance_m, " m; are two keypoints on the same spot?)"));
  }
  return v / n;
}

}  // namespace

Eigen::Isometry3d palm_frame_from_points(const Eigen::Vector3d& wrist,
                                         const std::vector<Eigen::Vector3d>& forward,
                                         const Eigen::Vector3d& radial_from,
                                         const Eigen::Vector3d& radial_to, const char* what) {
  TT_CHECK(!forward.empty(), "palm frame needs a forward point");
  if (!wrist.allFinite() || !radial_from.allFinite() || !radial_to.allFinite())
    throw Error(str(what, ": a palm point is not finite"));
  Eigen::Vector3d z = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : forward) {
    if (!p.allFinite()) throw Error(str(what, ": a palm point is not finite"));
    z += unit_or_throw(p - wrist, what, "the direction wrist -> forward MCP");
  }
  z = unit_or_throw(z, what, "the mean forward direction");
  const Eigen::Vector3d r = radial_to - radial_from;
  const Eigen::Vector3d x_raw = r - r.dot(z) * z;
  // x must keep a real component across z: |x_raw| / |r| = sin(angle between r and z).
  if (!(x_raw.norm() > 0.05 * r.norm()) || !(r.norm() > kMinDistance_m)) {
    throw Error(str(what, ": the radial direction (", r.transpose(), ") is parallel to the palm's ",
                    "forward axis (", z.transpose(), "): the palm points are collinear"));
  }
  const Eigen::Vector3d x = x_raw.normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << x, y, z;
  T.translation() = wrist;
  return T;
}

RetargetReference measure_retarget_reference(const RobotModel& model, const HandMapping& mapping) {
  RetargetReference ref;
  ref.q_neutral = neutral_configuration(model);
  for (int i = 0; i < model.num_dofs(); ++i) {
    ref.q_neutral[i] = std::clamp(ref.q_neutral[i], mapping.lower_limits[i], mapping.upper_limits[i]);
  }
  for (const FixedJoint& f : mapping.fixed_joints) ref.q_neutral[f.dof] = f.value;
  LinkPoses T_root_link;
  forward_kinematics(model, ref.q_neutral, &T_root_link);
  const Eigen::Isometry3d T_palm_root = T_root_link[mapping.palm_link].inverse();
  auto in_palm = [&](const RobotPoint& p) {
    return Eigen::Vector3d(T_palm_root * (T_root_link[p.link] * p.point_link));
  };
  auto keypoint = [&](BigHandKeypoint kp) { return in_palm(mapping.keypoints[static_cast<int>(kp)]); };

  std::vector<Eigen::Vector3d> forward;
  for (BigHandKeypoint kp : mapping.palm_frame.forward) forward.push_back(keypoint(kp));
  const std::string what = str("robot palm frame (mapping ", mapping.source, ")");
  ref.T_palm_frame = palm_frame_from_points(keypoint(mapping.palm_frame.wrist), forward,
                                            keypoint(mapping.palm_frame.radial_from),
                                            keypoint(mapping.palm_frame.radial_to), what.c_str());
  for (const FingerMapping& finger : mapping.fingers) {
    std::vector<Eigen::Vector3d> points;
    std::vector<double> lengths;
    for (const RobotPoint& p : finger.robot_chain) points.push_back(in_palm(p));
    for (size_t k = 1; k < points.size(); ++k) {
      const double L = (points[k] - points[k - 1]).norm();
      if (L < kMinSegment_m) {
        throw Error(str(mapping.source, ": finger '", finger.name, "': robot points of ",
                        bighand_keypoint_name(finger.chain[k - 1]), " and ",
                        bighand_keypoint_name(finger.chain[k]), " are ", L * 1e3,
                        " mm apart at the neutral pose (expected a phalanx length; do they name ",
                        "the same joint?)"));
      }
      lengths.push_back(L);
    }
    ref.chain_points_palm_m.push_back(std::move(points));
    ref.segment_lengths_m.push_back(std::move(lengths));
  }
  return ref;
}

void compute_retarget_goals(const HandMapping& mapping, const RetargetReference& reference,
                            const HumanKeypoints& human_keypoints_m, RetargetGoals* goals) {
  // Mirroring one axis turns a left hand into a right one; which axis does not matter, since only
  // directions relative to the palm frame built below are used.
  HumanKeypoints h = human_keypoints_m;
  if (mapping.human_side == HandSide::kLeft)
    for (Eigen::Vector3d& p : h) p.x() = -p.x();
  for (int i = 0; i < kNumBigHandKeypoints; ++i) {
    if (!h[i].allFinite()) {
      throw Error(str("human keypoint ", bighand_keypoint_name(static_cast<BigHandKeypoint>(i)),
                      " is not finite"));
    }
  }
  auto at = [&](BigHandKeypoint kp) -> const Eigen::Vector3d& { return h[static_cast<int>(kp)]; };

  std::vector<Eigen::Vector3d> forward;
  forward.reserve(mapping.palm_frame.forward.size());
  for (BigHandKeypoint kp : mapping.palm_frame.forward) forward.push_back(at(kp));
  goals->T_input_human =
      palm_frame_from_points(at(mapping.palm_frame.wrist), forward, at(mapping.palm_frame.radial_from),
                             at(mapping.palm_frame.radial_to), "human palm frame");
  // Input directions -> robot palm directions: R_palm_R * R_input_H^T.
  const Eigen::Matrix3d R_palm_input =
      reference.T_palm_frame.linear() * goals->T_input_human.linear().transpose();

  auto bone = [&](BigHandKeypoint from, BigHandKeypoint to) {
    const Eigen::Vector3d d = at(to) - at(from);
    const double n = d.norm();
    if (!(n > kMinDistance_m)) {
      throw Error(str("human bone ", bighand_keypoint_name(from), " -> ", bighand_keypoint_name(to),
                      " has length ", n, " m (the two keypoints coincide)"));
    }
    return Eigen::Vector3d(R_palm_input * (d / n));
  };

  goals->fingers.resize(mapping.fingers.size());
  for (size_t f = 0; f < mapping.fingers.size(); ++f) {
    const FingerMapping& finger = mapping.fingers[f];
    FingerGoals& g = goals->fingers[f];
    g.offsets_palm_m.resize(finger.chain.size());
    g.offsets_palm_m[0].setZero();
    for (size_t k = 1; k < finger.chain.size(); ++k) {
      g.offsets_palm_m[k] = g.offsets_palm_m[k - 1] +
                            reference.segment_lengths_m[f][k - 1] *
                                bone(finger.chain[k - 1], finger.chain[k]);
    }
    g.directions_palm.resize(finger.direction_goals.size());
    for (size_t d = 0; d < finger.direction_goals.size(); ++d) {
      const DirectionGoalSpec& spec = finger.direction_goals[d];
      g.directions_palm[d] = bone(spec.human_from, spec.human_to);
    }
  }
}

RetargetGoals compute_retarget_goals(const HandMapping& mapping, const RetargetReference& reference,
                                     const HumanKeypoints& human_keypoints_m) {
  RetargetGoals goals;
  compute_retarget_goals(mapping, reference, human_keypoints_m, &goals);
  return goals;
}

}  // namespace transteleop
