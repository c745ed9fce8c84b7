#include "render/human_hand_joints.h"

#include <array>

#include "core/error.h"

namespace transteleop {
namespace {

constexpr std::array<const char*, kNumHumanHandJoints> kJointNames = {
    "wrist",
    "thumb-metacarpal", "thumb-phalanx-proximal", "thumb-phalanx-distal", "thumb-tip",
    "index-finger-metacarpal", "index-finger-phalanx-proximal",
    "index-finger-phalanx-intermediate", "index-finger-phalanx-distal", "index-finger-tip",
    "middle-finger-metacarpal", "middle-finger-phalanx-proximal",
    "middle-finger-phalanx-intermediate", "middle-finger-phalanx-distal", "middle-finger-tip",
    "ring-finger-metacarpal", "ring-finger-phalanx-proximal",
    "ring-finger-phalanx-intermediate", "ring-finger-phalanx-distal", "ring-finger-tip",
    "pinky-finger-metacarpal", "pinky-finger-phalanx-proximal",
    "pinky-finger-phalanx-intermediate", "pinky-finger-phalanx-distal", "pinky-finger-tip",
};

constexpr std::array<const char*, kNumBigHandKeypoints> kKeypointNames = {
    "Wrist", "TMCP", "IMCP", "MMCP", "RMCP", "PMCP", "TPIP", "TDIP", "TTIP", "IPIP", "IDIP",
    "ITIP", "MPIP", "MDIP", "MTIP", "RPIP", "RDIP", "RTIP", "PPIP", "PDIP", "PTIP",
};

using J = HumanHandJoint;
constexpr std::array<HumanHandJoint, kNumBigHandKeypoints> kKeypointJoints = {
    J::kWrist,
    J::kThumbMetacarpal, J::kIndexPhalanxProximal, J::kMiddlePhalanxProximal,
    J::kRingPhalanxProximal, J::kPinkyPhalanxProximal,
    J::kThumbPhalanxProximal, J::kThumbPhalanxDistal, J::kThumbTip,
    J::kIndexPhalanxIntermediate, J::kIndexPhalanxDistal, J::kIndexTip,
    J::kMiddlePhalanxIntermediate, J::kMiddlePhalanxDistal, J::kMiddleTip,
    J::kRingPhalanxIntermediate, J::kRingPhalanxDistal, J::kRingTip,
    J::kPinkyPhalanxIntermediate, J::kPinkyPhalanxDistal, J::kPinkyTip,
};

int checked_index(int i, int n, const char* what) {
  TT_CHECK(i >= 0 && i < n, what, " index ", i, " out of [0, ", n, ")");
  return i;
}

}  // namespace

const char* hand_side_name(HandSide side) { return side == HandSide::kRight ? "right" : "left"; }

const char* human_hand_joint_name(HumanHandJoint joint) {
  return kJointNames[checked_index(static_cast<int>(joint), kNumHumanHandJoints, "joint")];
}

std::optional<HumanHandJoint> human_hand_joint_from_name(std::string_view name) {
  for (int i = 0; i < kNumHumanHandJoints; ++i) {
    if (name == kJointNames[i]) return static_cast<HumanHandJoint>(i);
  }
  return std::nullopt;
}

std::optional<HumanHandJoint> human_hand_joint_parent(HumanHandJoint joint) {
  const int i = checked_index(static_cast<int>(joint), kNumHumanHandJoints, "joint");
  if (i == 0) return std::nullopt;
  // Each finger is a contiguous run in spec order: the thumb at 1..4 (4 joints), then four
  // fingers of 5 joints each starting at 5. The first joint of a run hangs off the wrist.
  const bool first_of_chain = (i == 1) || (i >= 5 && (i - 5) % 5 == 0);
  return first_of_chain ? HumanHandJoint::kWrist : static_cast<HumanHandJoint>(i - 1);
}

const char* bighand_keypoint_name(BigHandKeypoint keypoint) {
  return kKeypointNames[checked_index(static_cast<int>(keypoint), kNumBigHandKeypoints,
                                      "keypoint")];
}

HumanHandJoint bighand_keypoint_joint(BigHandKeypoint keypoint) {
  return kKeypointJoints[checked_index(static_cast<int>(keypoint), kNumBigHandKeypoints,
                                       "keypoint")];
}

}  // namespace transteleop
