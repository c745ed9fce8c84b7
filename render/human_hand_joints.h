// The human hand skeleton's names: the 25 joints of the WebXR hand-input spec (the joints the
// rigged WebXR generic-hand mesh is skinned to) and the 21 BigHand2.2M keypoints the paired
// dataset uses (docs/paper_facts.md section 4), with the map from one to the other.
#pragma once

#include <optional>
#include <string_view>

namespace transteleop {

enum class HandSide { kRight, kLeft };
const char* hand_side_name(HandSide side);  // "right", "left"

// WebXR hand-input joints in the spec's order: every joint comes after its parent.
// A WebXR "joint" is the proximal end of the bone of the same name, e.g.
// index-finger-phalanx-intermediate sits at the PIP joint; the *-tip joints are the fingertips.
enum class HumanHandJoint : int {
  kWrist = 0,
  kThumbMetacarpal,      // thumb CMC (trapeziometacarpal) joint
  kThumbPhalanxProximal, // thumb MCP
  kThumbPhalanxDistal,   // thumb IP
  kThumbTip,
  kIndexMetacarpal,      // the finger's CMC, inside the palm (no DoF in HandPose)
  kIndexPhalanxProximal, // MCP (knuckle)
  kIndexPhalanxIntermediate,  // PIP
  kIndexPhalanxDistal,   // DIP
  kIndexTip,
  kMiddleMetacarpal,
  kMiddlePhalanxProximal,
  kMiddlePhalanxIntermediate,
  kMiddlePhalanxDistal,
  kMiddleTip,
  kRingMetacarpal,
  kRingPhalanxProximal,
  kRingPhalanxIntermediate,
  kRingPhalanxDistal,
  kRingTip,
  kPinkyMetacarpal,
  kPinkyPhalanxProximal,
  kPinkyPhalanxIntermediate,
  kPinkyPhalanxDistal,
  kPinkyTip,
};
inline constexpr int kNumHumanHandJoints = 25;

// "wrist", "thumb-metacarpal", ..., "pinky-finger-tip" (the node names in the glTF file).
const char* human_hand_joint_name(HumanHandJoint joint);
std::optional<HumanHandJoint> human_hand_joint_from_name(std::string_view name);

// The spec's skeleton: each finger is a chain wrist -> metacarpal -> ... -> tip.
// The wrist has no parent (returns nullopt).
std::optional<HumanHandJoint> human_hand_joint_parent(HumanHandJoint joint);

// BigHand2.2M keypoint order: Wrist, the five MCPs, then per finger (T, I, M, R, P) PIP, DIP, TIP.
enum class BigHandKeypoint : int {
  kWrist = 0,
  kTMCP, kIMCP, kMMCP, kRMCP, kPMCP,
  kTPIP, kTDIP, kTTIP,
  kIPIP, kIDIP, kITIP,
  kMPIP, kMDIP, kMTIP,
  kRPIP, kRDIP, kRTIP,
  kPPIP, kPDIP, kPTIP,
};
inline constexpr int kNumBigHandKeypoints = 21;

// "Wrist", "TMCP", ... "PTIP".
const char* bighand_keypoint_name(BigHandKeypoint keypoint);

// The WebXR joint whose origin is the keypoint.
//   Wrist = wrist.
//   Fingers (I, M, R, P): MCP = <finger>-phalanx-proximal, PIP = -phalanx-intermediate,
//     DIP = -phalanx-distal, TIP = -tip (each joint at the proximal end of the bone it names).
//   Thumb: BigHand labels the thumb like a finger, four points from the base to the tip, and
//     the WebXR thumb has exactly four joints from the base to the tip, so they map in order:
//     TMCP = thumb-metacarpal (anatomically the CMC joint at the base of the thumb),
//     TPIP = thumb-phalanx-proximal (anatomical MCP), TDIP = thumb-phalanx-distal (anatomical
//     IP), TTIP = thumb-tip. This is the usual 21-keypoint convention (the thumb's first point
//     is its base joint, as in MANO-based sets); mapping TMCP to the anatomical MCP would leave
//     no WebXR joint for TDIP.
HumanHandJoint bighand_keypoint_joint(BigHandKeypoint keypoint);

}  // namespace transteleop
