#include "render/hand_pose.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace transteleop {
namespace {

struct DofInfo {
  const char* name;
  AngleRange limits;
};

// The table behind the ranges documented in hand_pose.h (keep the two in step).
constexpr std::array<DofInfo, kNumHandDofs> kDofs = {{
    {"thumb_cmc_flexion", {-0.35, 0.87}},
    {"thumb_cmc_abduction", {-0.26, 0.79}},
    {"thumb_mcp_flexion", {-0.17, 1.05}},
    {"thumb_ip_flexion", {-0.26, 1.40}},
    {"index_mcp_flexion", {-0.35, 1.57}},
    {"index_mcp_abduction", {-0.17, 0.35}},
    {"index_pip_flexion", {0.0, 1.92}},
    {"index_dip_flexion", {-0.17, 1.40}},
    {"middle_mcp_flexion", {-0.35, 1.57}},
    {"middle_mcp_abduction", {-0.26, 0.26}},
    {"middle_pip_flexion", {0.0, 1.92}},
    {"middle_dip_flexion", {-0.17, 1.40}},
    {"ring_mcp_flexion", {-0.35, 1.57}},
    {"ring_mcp_abduction", {-0.17, 0.26}},
    {"ring_pip_flexion", {0.0, 1.92}},
    {"ring_dip_flexion", {-0.17, 1.40}},
    {"pinky_mcp_flexion", {-0.35, 1.57}},
    {"pinky_mcp_abduction", {-0.17, 0.44}},
    {"pinky_pip_flexion", {0.0, 1.92}},
    {"pinky_dip_flexion", {-0.17, 1.40}},
}};

int dof_index(HandDof dof) {
  const int i = static_cast<int>(dof);
  TT_CHECK(i >= 0 && i < kNumHandDofs, "HandDof ", i, " out of range");
  return i;
}

// Finger f's four DoFs are consecutive from 4 + 4 f: MCP flexion, MCP abduction, PIP, DIP.
HandDof finger_dof(LongFinger finger, int offset) {
  const int f = static_cast<int>(finger);
  TT_CHECK(f >= 0 && f < 4, "LongFinger ", f, " out of range");
  return static_cast<HandDof>(4 + 4 * f + offset);
}

// The DIP entries: offset 3 of each long finger's block of four.
bool is_dip(int i) { return i >= 4 && (i - 4) % 4 == 3; }

std::string range_text(const AngleRange& r) {
  return str("[", r.lower_rad, ", ", r.upper_rad, "]");
}

}  // namespace

HandDof mcp_flexion_dof(LongFinger finger) { return finger_dof(finger, 0); }
HandDof mcp_abduction_dof(LongFinger finger) { return finger_dof(finger, 1); }
HandDof pip_flexion_dof(LongFinger finger) { return finger_dof(finger, 2); }
HandDof dip_flexion_dof(LongFinger finger) { return finger_dof(finger, 3); }

const char* hand_dof_name(HandDof dof) { return kDofs[dof_index(dof)].name; }

std::optional<HandDof> hand_dof_from_name(std::string_view name) {
  for (int i = 0; i < kNumHandDofs; ++i) {
    if (name == kDofs[i].name) return static_cast<HandDof>(i);
  }
  return std::nullopt;
}

AngleRange hand_dof_limits(HandDof dof) { return kDofs[dof_index(dof)].limits; }

std::array<double, kNumHandDofs> effective_hand_angles(const HandPose& pose) {
  std::array<double, kNumHandDofs> angles = pose.angles_rad;
  if (pose.couple_dip_to_pip) {
    for (int f = 0; f < 4; ++f) {
      const auto finger = static_cast<LongFinger>(f);
      angles[static_cast<int>(dip_flexion_dof(finger))] =
          kDipPerPipCoupling * angles[static_cast<int>(pip_flexion_dof(finger))];
    }
  }
  return angles;
}

void check_hand_pose(const HandPose& pose) {
  const std::array<double, kNumHandDofs> angles = effective_hand_angles(pose);
  for (int i = 0; i < kNumHandDofs; ++i) {
    const AngleRange& r = kDofs[i].limits;
    if (!r.contains(angles[i])) {  // also rejects NaN
      const bool derived = pose.couple_dip_to_pip && is_dip(i);
      throw Error(str("hand pose: ", kDofs[i].name, " = ", angles[i], " rad is outside its range ",
                      range_text(r), " rad", derived ? " (derived as 2/3 of the PIP angle)" : "",
                      "; clamp_hand_pose() clamps instead of rejecting"));
    }
  }
  if (!(pose.scale >= kMinHandScale && pose.scale <= kMaxHandScale)) {
    throw Error(str("hand pose: scale = ", pose.scale, " is outside its range [", kMinHandScale,
                    ", ", kMaxHandScale, "] (uniform per-person hand scale about the wrist)"));
  }
  const Eigen::Matrix4d& T = pose.T_world_wrist.matrix();
  if (!T.allFinite()) {
    throw Error(str("hand pose: T_world_wrist has non-finite entries:\n", T));
  }
  const Eigen::Matrix3d R = pose.T_world_wrist.linear();
  const double orthonormality_error = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality_error > 1e-6 || R.determinant() < 0.0) {
    throw Error(str("hand pose: T_world_wrist's rotation is not a rotation (|R^T R - I| = ",
                    orthonormality_error, ", det = ", R.determinant(),
                    "); expected an orthonormal, right-handed 3x3 block"));
  }
}

std::vector<std::string> clamp_hand_pose(HandPose* pose) {
  TT_CHECK(pose != nullptr);
  std::vector<std::string> warnings;
  for (int i = 0; i < kNumHandDofs; ++i) {
    const bool ignored = pose->couple_dip_to_pip && is_dip(i);  // derived from the PIP
    double& angle = pose->angles_rad[i];
    const AngleRange& r = kDofs[i].limits;
    if (ignored || std::isnan(angle) || r.contains(angle)) continue;
    const double clamped = std::clamp(angle, r.lower_rad, r.upper_rad);
    warnings.push_back(str(kDofs[i].name, " = ", angle, " rad clamped to ", clamped, " (range ",
                           range_text(r), ")"));
    angle = clamped;
  }
  if (!std::isnan(pose->scale) && (pose->scale < kMinHandScale || pose->scale > kMaxHandScale)) {
    const double clamped = std::clamp(pose->scale, kMinHandScale, kMaxHandScale);
    warnings.push_back(str("scale = ", pose->scale, " clamped to ", clamped, " (range [",
                           kMinHandScale, ", ", kMaxHandScale, "])"));
    pose->scale = clamped;
  }
  return warnings;
}

}  // namespace transteleop
