// The human hand pose: 20 joint angles with anatomical limits, a wrist pose and a per-person
// scale. This is the parameter vector the dataset generator samples and the human hand model
// (human_hand_skinning.h) turns into a posed mesh and 21 keypoints.
//
// Angles are relative to the WebXR mesh's bind pose (a relaxed open hand, fingers nearly
// straight, thumb resting in front of the index finger): 0 everywhere is that pose. Signs:
//   flexion  > 0 curls the bone toward the palm (fingers) or toward the thumb pad (thumb);
//   finger MCP abduction > 0 spreads the finger away from the middle finger (for the middle
//     finger itself: toward the thumb side); < 0 brings it toward / over the middle finger;
//   thumb CMC abduction > 0 lifts the thumb away from the palm plane (palmar abduction).
// The axes themselves are derived from the bind skeleton (human_hand_anatomy.h).
//
// Ranges (radians; degrees for reading), the same for the right and the left hand:
//   index/middle/ring/pinky MCP flexion    [-0.35, 1.57]   (-20 .. 90 deg; < 0 hyperextension)
//   index  MCP abduction                   [-0.17, 0.35]   (-10 .. 20 deg)
//   middle MCP abduction                   [-0.26, 0.26]   (-15 .. 15 deg)
//   ring   MCP abduction                   [-0.17, 0.26]   (-10 .. 15 deg)
//   pinky  MCP abduction                   [-0.17, 0.44]   (-10 .. 25 deg)
//   index/middle/ring/pinky PIP flexion    [ 0.00, 1.92]   (  0 .. 110 deg)
//   index/middle/ring/pinky DIP flexion    [-0.17, 1.40]   (-10 .. 80 deg)
//   thumb CMC flexion                      [-0.35, 0.87]   (-20 .. 50 deg)
//   thumb CMC abduction                    [-0.26, 0.79]   (-15 .. 45 deg)
//   thumb MCP flexion                      [-0.17, 1.05]   (-10 .. 60 deg)
//   thumb IP  flexion                      [-0.26, 1.40]   (-15 .. 80 deg)
//   hand scale                             [0.85, 1.15]    (uniform, about the wrist)
// DIP coupling (couple_dip_to_pip): DIP = 2/3 PIP for the four fingers, the usual tendon
// coupling of a finger that is not pressed against anything; the stored DIP angles are then
// ignored. PIP in [0, 1.92] gives DIP in [0, 1.28], inside the DIP range.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace transteleop {

enum class HandDof : int {
  kThumbCmcFlexion = 0,
  kThumbCmcAbduction,
  kThumbMcpFlexion,
  kThumbIpFlexion,
  kIndexMcpFlexion,
  kIndexMcpAbduction,
  kIndexPipFlexion,
  kIndexDipFlexion,
  kMiddleMcpFlexion,
  kMiddleMcpAbduction,
  kMiddlePipFlexion,
  kMiddleDipFlexion,
  kRingMcpFlexion,
  kRingMcpAbduction,
  kRingPipFlexion,
  kRingDipFlexion,
  kPinkyMcpFlexion,
  kPinkyMcpAbduction,
  kPinkyPipFlexion,
  kPinkyDipFlexion,
};
inline constexpr int kNumHandDofs = 20;

// The four long fingers, for the per-finger DoF helpers (the thumb has its own DoFs).
enum class LongFinger : int { kIndex = 0, kMiddle, kRing, kPinky };
HandDof mcp_flexion_dof(LongFinger finger);
HandDof mcp_abduction_dof(LongFinger finger);
HandDof pip_flexion_dof(LongFinger finger);
HandDof dip_flexion_dof(LongFinger finger);

struct AngleRange {
  double lower_rad = 0.0;
  double upper_rad = 0.0;
  bool contains(double angle_rad) const { return angle_rad >= lower_rad && angle_rad <= upper_rad; }
};

// "thumb_cmc_flexion", ..., "pinky_dip_flexion" (the names configs and messages use).
const char* hand_dof_name(HandDof dof);
std::optional<HandDof> hand_dof_from_name(std::string_view name);
AngleRange hand_dof_limits(HandDof dof);

inline constexpr double kMinHandScale = 0.85;
inline constexpr double kMaxHandScale = 1.15;
inline constexpr double kDipPerPipCoupling = 2.0 / 3.0;

struct HandPose {
  std::array<double, kNumHandDofs> angles_rad{};  // indexed by HandDof; 0 = bind pose
  // The hand's wrist frame (human_hand_anatomy.h: origin at the wrist joint, +z toward the
  // middle-finger MCP, +y out of the palm) in the world.
  Eigen::Isometry3d T_world_wrist = Eigen::Isometry3d::Identity();
  double scale = 1.0;              // uniform, about the wrist; 1 = the mesh's own size
  bool couple_dip_to_pip = false;  // DIP = 2/3 PIP; the DIP entries of angles_rad are ignored

  double& operator[](HandDof dof) { return angles_rad[static_cast<int>(dof)]; }
  double operator[](HandDof dof) const { return angles_rad[static_cast<int>(dof)]; }
};

// The angles the skeleton is posed with: angles_rad with the DIP coupling applied.
std::array<double, kNumHandDofs> effective_hand_angles(const HandPose& pose);

// Strict check (posing calls it): throws Error naming the first bad parameter, its value and its
// range. Checks every effective angle against its limits, the scale against
// [kMinHandScale, kMaxHandScale], that everything is finite and that T_world_wrist's rotation is
// orthonormal (to 1e-6).
void check_hand_pose(const HandPose& pose);

// Lenient alternative for samplers: clamps the angles (the effective ones: with coupling, PIP)
// and the scale into range and returns one warning per clamped parameter, e.g.
// "index_pip_flexion = 2.1 rad clamped to 1.92 (range [0, 1.92])". NaN angles are not clamped
// (check_hand_pose rejects them).
std::vector<std::string> clamp_hand_pose(HandPose* pose);

}  // namespace transteleop
