#include "render/human_hand_anatomy.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace transteleop {
namespace {

using Eigen::Vector3d;
using J = HumanHandJoint;

// The thumb tip must sit at least this far on the declared palmar side of the palm plane for
// the handedness check to trust it; the WebXR rest pose has it about 50 mm in front of the palm.
constexpr double kHandednessMargin_m = 0.005;
constexpr double kMinBoneLength_m = 0.001;

class AnatomyBuilder {
 public:
  AnatomyBuilder(const std::array<Eigen::Affine3d, kNumHumanHandJoints>& T_file_joint,
                 HandSide side, const std::string& source)
      : T_file_joint_(T_file_joint), side_(side), source_(source) {}

  HandAnatomy build() {
    const Vector3d wrist = position(J::kWrist);
    const Vector3d radial = position(J::kIndexPhalanxProximal) - position(J::kPinkyPhalanxProximal);
    const Vector3d distal = position(J::kMiddlePhalanxProximal) - wrist;
    if (radial.norm() < kMinBoneLength_m || distal.norm() < kMinBoneLength_m) {
      fail(str("the palm is degenerate: |index MCP - pinky MCP| = ", radial.norm(),
               " m, |middle MCP - wrist| = ", distal.norm(), " m (expected centimetres)"));
    }
    // Right palm faces r x f (palm toward the viewer, fingers up: the thumb is on the viewer's
    // right, so radial = +x, distal = +y, palmar = +z = x cross y); a left palm faces f x r.
    const Vector3d right_palmar = radial.cross(distal).normalized();
    const double thumb_offset_m = (position(J::kThumbTip) - wrist).dot(right_palmar);
    const bool looks_right = thumb_offset_m > kHandednessMargin_m;
    const bool looks_left = thumb_offset_m < -kHandednessMargin_m;
    if ((side_ == HandSide::kRight && looks_left) || (side_ == HandSide::kLeft && looks_right)) {
      fail(str("expected a ", hand_side_name(side_), " hand, but the thumb tip lies ",
               std::abs(thumb_offset_m) * 1000.0, " mm on the palmar side of a ",
               looks_left ? "left" : "right", " hand; load it as ",
               looks_left ? "HandSide::kLeft" : "HandSide::kRight", " (or is the file mirrored?)"));
    }
    palm_normal_ = side_ == HandSide::kRight ? right_palmar : Vector3d(-right_palmar);
    radial_ = radial.normalized();

    HandAnatomy anatomy;
    anatomy.palm_normal_file = palm_normal_;
    const Vector3d z = distal.normalized();
    const Vector3d y = (palm_normal_ - palm_normal_.dot(z) * z).normalized();
    anatomy.T_file_wrist.linear() << y.cross(z), y, z;
    anatomy.T_file_wrist.translation() = wrist;

    // Four long fingers: joints metacarpal, proximal (MCP), intermediate (PIP), distal (DIP), tip.
    for (int f = 0; f < 4; ++f) {
      const auto finger = static_cast<LongFinger>(f);
      const int base = static_cast<int>(J::kIndexMetacarpal) + 5 * f;
      const auto mcp = static_cast<J>(base + 1);
      const auto pip = static_cast<J>(base + 2);
      const auto dip = static_cast<J>(base + 3);
      const auto tip = static_cast<J>(base + 4);
      // Index and middle abduct toward the thumb side, ring and pinky toward the little-finger side.
      const Vector3d abduction_target = f <= 1 ? radial_ : Vector3d(-radial_);
      anatomy.dof_axes[idx(mcp_abduction_dof(finger))] =
          abduction_axis(mcp, pip, palm_normal_, abduction_target);
      anatomy.dof_axes[idx(mcp_flexion_dof(finger))] = flexion_axis(mcp, pip, palm_normal_);
      anatomy.dof_axes[idx(pip_flexion_dof(finger))] = flexion_axis(pip, dip, palm_normal_);
      anatomy.dof_axes[idx(dip_flexion_dof(finger))] = flexion_axis(dip, tip, palm_normal_);
    }

    // Thumb: metacarpal (CMC), proximal (MCP), distal (IP), tip.
    anatomy.dof_axes[idx(HandDof::kThumbCmcAbduction)] = abduction_axis(
        J::kThumbMetacarpal, J::kThumbPhalanxProximal, pad_normal(J::kThumbMetacarpal,
                                                                  J::kThumbPhalanxProximal),
        palm_normal_);
    anatomy.dof_axes[idx(HandDof::kThumbCmcFlexion)] =
        flexion_axis(J::kThumbMetacarpal, J::kThumbPhalanxProximal,
                     pad_normal(J::kThumbMetacarpal, J::kThumbPhalanxProximal));
    anatomy.dof_axes[idx(HandDof::kThumbMcpFlexion)] =
        flexion_axis(J::kThumbPhalanxProximal, J::kThumbPhalanxDistal,
                     pad_normal(J::kThumbPhalanxProximal, J::kThumbPhalanxDistal));
    anatomy.dof_axes[idx(HandDof::kThumbIpFlexion)] =
        flexion_axis(J::kThumbPhalanxDistal, J::kThumbTip,
                     pad_normal(J::kThumbPhalanxDistal, J::kThumbTip));
    return anatomy;
  }

 private:
  static int idx(HandDof dof) { return static_cast<int>(dof); }

  Vector3d position(J joint) const { return T_file_joint_[static_cast<int>(joint)].translation(); }

  [[noreturn]] void fail(const std::string& what) const {
    throw Error(str("human hand '", source_, "': ", what));
  }

  // Unit bind direction of the bone from `joint` to `child`.
  Vector3d bone_direction(J joint, J child) const {
    const Vector3d d = position(child) - position(joint);
    if (d.norm() < kMinBoneLength_m) {
      fail(str("joints '", human_hand_joint_name(joint), "' and '", human_hand_joint_name(child),
               "' are ", d.norm() * 1000.0, " mm apart; expected a bone of at least ",
               kMinBoneLength_m * 1000.0, " mm"));
    }
    return d.normalized();
  }

  // A world (file) direction expressed in the joint's bind frame, unit length.
  Vector3d to_joint_frame(J joint, const Vector3d& v_file) const {
    return (T_file_joint_[static_cast<int>(joint)].linear().inverse() * v_file).normalized();
  }

  // Flexion turns the bone d toward `palmar`: axis d x palmar, since rotating d by +theta about
  // a = d x n gives d cos(theta) + (a x d) sin(theta) and a x d = n - (n.d) d.
  HandDofAxis flexion_axis(J joint, J child, const Vector3d& palmar) const {
    const Vector3d d = bone_direction(joint, child);
    const Vector3d a = d.cross(palmar);
    if (a.norm() < 0.1) {
      fail(str("bone '", human_hand_joint_name(joint), "' points along the palmar direction (",
               "angle ", std::acos(std::clamp(d.dot(palmar), -1.0, 1.0)),
               " rad); expected it roughly in the palm plane, so its flexion axis is defined"));
    }
    return {joint, to_joint_frame(joint, a.normalized())};
  }

  // Abduction turns d about `normal` (made orthogonal to d); the sign makes +theta move d toward
  // `target` (rotating d about a moves it along a x d).
  HandDofAxis abduction_axis(J joint, J child, const Vector3d& normal,
                             const Vector3d& target) const {
    const Vector3d d = bone_direction(joint, child);
    Vector3d a = (normal - normal.dot(d) * d).normalized();
    if (a.cross(d).dot(target) < 0.0) a = -a;
    return {joint, to_joint_frame(joint, a)};
  }

  // The thumb pad normal at `joint`: the joint frame's -Y (WebXR: out of the palmar skin), made
  // orthogonal to the bone. Sanity: it faces across the palm (toward the little-finger side).
  Vector3d pad_normal(J joint, J child) const {
    const Vector3d d = bone_direction(joint, child);
    const Vector3d minus_y = -T_file_joint_[static_cast<int>(joint)].linear().col(1);
    const Vector3d p = (minus_y - minus_y.dot(d) * d).normalized();
    if (p.dot(-radial_) < 0.3) {
      fail(str("the frame of joint '", human_hand_joint_name(joint), "' has its -Y axis (",
               minus_y.transpose(), ") not facing across the palm (toward the little finger, ",
               (-radial_).transpose(),
               "); expected the WebXR joint convention (-Y out of the palmar skin)"));
    }
    return p;
  }

  const std::array<Eigen::Affine3d, kNumHumanHandJoints>& T_file_joint_;
  HandSide side_;
  const std::string& source_;
  Vector3d palm_normal_ = Vector3d::Zero();
  Vector3d radial_ = Vector3d::Zero();
};

}  // namespace

HandAnatomy derive_hand_anatomy(const std::array<Eigen::Affine3d, kNumHumanHandJoints>& T_file_joint,
                                HandSide side, const std::string& source) {
  return AnatomyBuilder(T_file_joint, side, source).build();
}

}  // namespace transteleop
