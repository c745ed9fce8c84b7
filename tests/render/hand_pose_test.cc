#include "render/hand_pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "core/error.h"

namespace transteleop {
namespace {

std::string check_error(const HandPose& pose) {
  try {
    check_hand_pose(pose);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(HandPose, NamesAreUniqueAndRoundTrip) {
  std::set<std::string> names;
  for (int i = 0; i < kNumHandDofs; ++i) {
    const auto dof = static_cast<HandDof>(i);
    names.insert(hand_dof_name(dof));
    ASSERT_TRUE(hand_dof_from_name(hand_dof_name(dof)).has_value());
    EXPECT_EQ(*hand_dof_from_name(hand_dof_name(dof)), dof);
  }
  EXPECT_EQ(names.size(), static_cast<size_t>(kNumHandDofs));
  EXPECT_FALSE(hand_dof_from_name("index_pip").has_value());
  EXPECT_STREQ(hand_dof_name(pip_flexion_dof(LongFinger::kRing)), "ring_pip_flexion");
  EXPECT_STREQ(hand_dof_name(mcp_abduction_dof(LongFinger::kPinky)), "pinky_mcp_abduction");
}

TEST(HandPose, LimitsAreAnatomicalAndContainTheBindPose) {
  for (int i = 0; i < kNumHandDofs; ++i) {
    const AngleRange r = hand_dof_limits(static_cast<HandDof>(i));
    EXPECT_LT(r.lower_rad, r.upper_rad) << hand_dof_name(static_cast<HandDof>(i));
    EXPECT_TRUE(r.contains(0.0)) << hand_dof_name(static_cast<HandDof>(i));
    EXPECT_LE(r.upper_rad - r.lower_rad, 2.0) << "no human joint turns more than ~115 deg";
  }
  // The documented values.
  EXPECT_DOUBLE_EQ(hand_dof_limits(HandDof::kIndexPipFlexion).lower_rad, 0.0);
  EXPECT_DOUBLE_EQ(hand_dof_limits(HandDof::kIndexPipFlexion).upper_rad, 1.92);
  EXPECT_DOUBLE_EQ(hand_dof_limits(HandDof::kMiddleMcpFlexion).upper_rad, 1.57);
  EXPECT_DOUBLE_EQ(hand_dof_limits(HandDof::kThumbIpFlexion).upper_rad, 1.40);
  // With coupling, every PIP in range gives a DIP in range.
  for (int f = 0; f < 4; ++f) {
    const auto finger = static_cast<LongFinger>(f);
    const AngleRange pip = hand_dof_limits(pip_flexion_dof(finger));
    const AngleRange dip = hand_dof_limits(dip_flexion_dof(finger));
    EXPECT_TRUE(dip.contains(kDipPerPipCoupling * pip.lower_rad));
    EXPECT_TRUE(dip.contains(kDipPerPipCoupling * pip.upper_rad));
  }
}

TEST(HandPose, DefaultPoseIsValid) { EXPECT_EQ(check_error(HandPose{}), ""); }

TEST(HandPose, AngleOutOfRangeNamesParameterValueAndRange) {
  HandPose pose;
  pose[HandDof::kIndexPipFlexion] = 2.5;
  const std::string error = check_error(pose);
  EXPECT_NE(error.find("index_pip_flexion"), std::string::npos) << error;
  EXPECT_NE(error.find("2.5"), std::string::npos) << error;
  EXPECT_NE(error.find("[0, 1.92]"), std::string::npos) << error;

  pose = HandPose{};
  pose[HandDof::kThumbCmcAbduction] = -0.5;
  EXPECT_NE(check_error(pose).find("thumb_cmc_abduction = -0.5"), std::string::npos);

  pose = HandPose{};
  pose[HandDof::kPinkyDipFlexion] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(check_error(pose).find("pinky_dip_flexion"), std::string::npos);
}

TEST(HandPose, ScaleAndWristPoseAreChecked) {
  HandPose pose;
  pose.scale = 1.3;
  std::string error = check_error(pose);
  EXPECT_NE(error.find("scale = 1.3"), std::string::npos) << error;
  EXPECT_NE(error.find("[0.85, 1.15]"), std::string::npos) << error;
  pose.scale = 0.85;
  EXPECT_EQ(check_error(pose), "");

  pose.T_world_wrist.linear() = 1.1 * Eigen::Matrix3d::Identity();
  EXPECT_NE(check_error(pose).find("not a rotation"), std::string::npos);
  pose.T_world_wrist.linear() = Eigen::Vector3d(1, 1, -1).asDiagonal();  // a reflection
  EXPECT_NE(check_error(pose).find("not a rotation"), std::string::npos);
  pose.T_world_wrist = Eigen::Isometry3d::Identity();
  pose.T_world_wrist.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_NE(check_error(pose).find("non-finite"), std::string::npos);
}

TEST(HandPose, DipCouplingDerivesDipAndIgnoresTheStoredValue) {
  HandPose pose;
  pose.couple_dip_to_pip = true;
  pose[HandDof::kMiddlePipFlexion] = 0.9;
  pose[HandDof::kMiddleDipFlexion] = 99.0;  // ignored: not checked, not used
  const auto angles = effective_hand_angles(pose);
  EXPECT_DOUBLE_EQ(angles[static_cast<int>(HandDof::kMiddleDipFlexion)], 0.6);
  EXPECT_DOUBLE_EQ(angles[static_cast<int>(HandDof::kMiddlePipFlexion)], 0.9);
  EXPECT_DOUBLE_EQ(angles[static_cast<int>(HandDof::kIndexDipFlexion)], 0.0);
  EXPECT_EQ(check_error(pose), "");
  pose.couple_dip_to_pip = false;
  EXPECT_NE(check_error(pose).find("middle_dip_flexion = 99"), std::string::npos);
  EXPECT_DOUBLE_EQ(effective_hand_angles(pose)[static_cast<int>(HandDof::kMiddleDipFlexion)], 99.0);
}

TEST(HandPose, ClampBringsEverythingIntoRangeWithOneWarningEach) {
  HandPose pose;
  pose[HandDof::kIndexPipFlexion] = 2.1;
  pose[HandDof::kThumbMcpFlexion] = -1.0;
  pose[HandDof::kRingMcpFlexion] = 0.5;  // in range: untouched
  pose.scale = 0.5;
  const std::vector<std::string> warnings = clamp_hand_pose(&pose);
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_NE(warnings[0].find("thumb_mcp_flexion = -1 rad clamped to -0.17"), std::string::npos)
      << warnings[0];
  EXPECT_NE(warnings[1].find("index_pip_flexion = 2.1 rad clamped to 1.92"), std::string::npos)
      << warnings[1];
  EXPECT_NE(warnings[2].find("scale = 0.5 clamped to 0.85"), std::string::npos) << warnings[2];
  EXPECT_DOUBLE_EQ(pose[HandDof::kIndexPipFlexion], 1.92);
  EXPECT_DOUBLE_EQ(pose[HandDof::kRingMcpFlexion], 0.5);
  EXPECT_EQ(check_error(pose), "");
  EXPECT_TRUE(clamp_hand_pose(&pose).empty());
}

}  // namespace
}  // namespace transteleop
