// The built-in Shadow hand against the real E3M5 URDF (test data), and the hand conventions
// (release joint order and limits, keypoints).
#include "render/shadow_builtin.h"

#include <gtest/gtest.h>

#include <random>

#include "core/error.h"
#include "render/joint_values.h"
#include "render/kinematics.h"
#include "render/primitive_meshes.h"
#include "render/robot_loader.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

// Link positions in the forearm frame (the two models' roots differ: the URDF has a "world" link
// above rh_forearm), m.
Eigen::Vector3d forearm_position(const RobotModel& m, const LinkPoses& T, const std::string& link) {
  const Eigen::Isometry3d& T_root_forearm = T[m.link_index("rh_forearm")];
  return T_root_forearm.inverse() * T[m.link_index(link)].translation();
}

TEST(ShadowBuiltin, AgreesWithTheRealUrdfOnKeypointsForRandomJoints) {
  ASSERT_TRUE(testing_support::shadow_urdf_present());
  const RobotModel builtin = load_robot_model(kShadowBuiltinSpec);
  RobotLoadOptions kinematics_only;
  kinematics_only.load_meshes = false;
  const RobotModel real = load_robot_model(testing_support::shadow_urdf_path(), kinematics_only);
  ASSERT_EQ(builtin.dof_names(), real.dof_names()) << "same coordinates, same URDF order";

  // Random joints within the intersection of the two models' limits, wrists included.
  Eigen::VectorXd lower(builtin.num_dofs()), upper(builtin.num_dofs());
  for (int i = 0; i < builtin.num_dofs(); ++i) {
    lower[i] = std::max(builtin.lower_limits()[i], real.lower_limits()[i]);
    upper[i] = std::min(builtin.upper_limits()[i], real.upper_limits()[i]);
    ASSERT_LT(lower[i], upper[i]) << builtin.dof_names()[i];
  }
  std::vector<std::string> links = shadow_keypoint_link_names();
  for (const std::string& tip : shadow_fingertip_link_names()) links.push_back(tip);
  links.push_back("rh_palm");
  std::mt19937 rng(2020);
  LinkPoses T_builtin, T_real;
  double worst_m = 0.0;
  std::string worst_link;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::VectorXd q = testing_support::random_configuration(lower, upper, &rng);
    forward_kinematics(builtin, q, &T_builtin);
    forward_kinematics(real, q, &T_real);
    for (const std::string& link : links) {
      const double d =
          (forearm_position(builtin, T_builtin, link) - forearm_position(real, T_real, link))
              .norm();
      if (d > worst_m) worst_m = d, worst_link = link;
    }
  }
  EXPECT_LT(worst_m, 0.5e-3) << "worst at " << worst_link;
}

// Bounding box of a link's visuals in its own frame (T_link_visual applied), m.
Eigen::AlignedBox3f link_box(const RobotModel& m, const std::string& link) {
  Eigen::AlignedBox3f box;
  for (const LinkVisual& v : m.link(m.link_index(link)).visuals) {
    for (const Eigen::Vector3f& p : v.mesh->vertices) box.extend(v.T_link_visual.cast<float>() * p);
  }
  return box;
}

TEST(ShadowBuiltin, RealMeshesSitInTheLinkFramesWhereTheBuiltinGeometryIs) {
  // The real URDF with its COLLADA meshes (mm, scaled by 0.001; five Z_UP): every link's meshes
  // in its link frame must overlap the built-in stand-in of that link. A rotated Z_UP mesh
  // (palm, forearm, distal phalanges) or a missing scale would put them far apart.
  ASSERT_TRUE(testing_support::shadow_urdf_present());
  const RobotModel real = load_robot_model(testing_support::shadow_urdf_path());
  const RobotModel builtin = load_robot_model(kShadowBuiltinSpec);
  int compared = 0;
  for (const RobotLink& l : real.links()) {
    if (l.visuals.empty()) continue;
    SCOPED_TRACE(l.name);
    for (const LinkVisual& v : l.visuals) EXPECT_GT(v.mesh->vertices.size(), 0u);
    const Eigen::AlignedBox3f r = link_box(real, l.name);
    if (r.sizes().maxCoeff() < 0.002f) continue;  // the URDF's 1 mm placeholder boxes
    ASSERT_GE(builtin.find_link(l.name), 0);
    const Eigen::AlignedBox3f b = link_box(builtin, l.name);
    EXPECT_LT((r.center() - b.center()).norm(), 0.015f)
        << "real " << r.center().transpose() << " built-in " << b.center().transpose();
    for (int k = 0; k < 3; ++k) {
      const float ratio = b.sizes()[k] / r.sizes()[k];
      EXPECT_GT(ratio, 0.5f) << "axis " << k << " real " << r.sizes().transpose();
      EXPECT_LT(ratio, 1.6f) << "axis " << k << " real " << r.sizes().transpose();
    }
    ++compared;
  }
  EXPECT_EQ(compared, 23);  // forearm, wrist, palm, 4 x 4 finger links, lf metacarpal, 3 thumb
}

TEST(ShadowBuiltin, ZeroPoseMatchesTheReference) {
  // docs/paper_facts.md section 7 (forearm frame): palm (0, -0.010, 0.247), fftip (0.033, -0.010, 0.438).
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  LinkPoses T;
  forward_kinematics(m, Eigen::VectorXd::Zero(m.num_dofs()), &T);
  EXPECT_LT((forearm_position(m, T, "rh_palm") - Eigen::Vector3d(0, -0.010, 0.247)).norm(), 1e-3);
  EXPECT_LT((forearm_position(m, T, "rh_fftip") - Eigen::Vector3d(0.033, -0.010, 0.438)).norm(),
            1e-3);
  // Bending FFJ3 by 90 degrees swings the finger (0.096 m from J3 to the tip) towards -y, the
  // palm side.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_dofs());
  q[m.dof_index("rh_FFJ3")] = 1.5707963267948966;
  forward_kinematics(m, q, &T);
  const Eigen::Vector3d tip = forearm_position(m, T, "rh_fftip");
  const Eigen::Vector3d knuckle = forearm_position(m, T, "rh_ffproximal");
  EXPECT_LT((tip - knuckle - Eigen::Vector3d(0, -0.096, 0)).norm(), 1e-9);
}

TEST(ShadowBuiltin, ReleaseOrderAndLimits) {
  const std::vector<std::string> names = shadow_release_joint_names();
  const std::vector<std::string> expected = {
      "rh_FFJ4", "rh_FFJ3", "rh_FFJ2", "rh_FFJ1", "rh_LFJ5", "rh_LFJ4", "rh_LFJ3", "rh_LFJ2",
      "rh_LFJ1", "rh_MFJ4", "rh_MFJ3", "rh_MFJ2", "rh_MFJ1", "rh_RFJ4", "rh_RFJ3", "rh_RFJ2",
      "rh_RFJ1", "rh_THJ5", "rh_THJ4", "rh_THJ3", "rh_THJ2", "rh_THJ1"};
  EXPECT_EQ(names, expected);
  const ReleaseJointLimits limits = shadow_release_joint_limits();
  const auto index = [&](const std::string& n) {
    return static_cast<int>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  EXPECT_EQ(limits.lower_rad[index("rh_MFJ4")], -0.349);
  EXPECT_EQ(limits.upper_rad[index("rh_LFJ5")], 0.785);
  EXPECT_EQ(limits.lower_rad[index("rh_RFJ3")], 0.0);
  EXPECT_EQ(limits.upper_rad[index("rh_FFJ1")], 1.571);
  EXPECT_EQ(limits.upper_rad[index("rh_THJ5")], 1.047);
  EXPECT_EQ(limits.upper_rad[index("rh_THJ4")], 1.222);
  EXPECT_EQ(limits.lower_rad[index("rh_THJ3")], -0.209);
  EXPECT_EQ(limits.lower_rad[index("rh_THJ2")], -0.524);
  EXPECT_EQ(limits.upper_rad[index("rh_THJ1")], 1.571);
  // Inside the model's own limits, up to the release's rounding to 1 mrad.
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  for (int i = 0; i < 22; ++i) {
    const int dof = m.dof_index(names[i]);
    EXPECT_GE(limits.lower_rad[i], m.lower_limits()[dof] - 1e-3) << names[i];
    EXPECT_LE(limits.upper_rad[i], m.upper_limits()[dof] + 1e-3) << names[i];
  }
}

TEST(ShadowBuiltin, ReleaseVectorMapsToTheModelByName) {
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  Eigen::VectorXd joints(22);
  for (int i = 0; i < 22; ++i) joints[i] = 0.01 * (i + 1);
  const Eigen::VectorXd q = shadow_q_from_release(m, joints);
  ASSERT_EQ(q.size(), 24);
  EXPECT_EQ(q[m.dof_index("rh_WRJ1")], 0.0);
  EXPECT_EQ(q[m.dof_index("rh_WRJ2")], 0.0);
  EXPECT_EQ(q[m.dof_index("rh_LFJ5")], 0.05);  // 5th in release order
  EXPECT_EQ(q[m.dof_index("rh_MFJ4")], 0.10);
  EXPECT_EQ(q[m.dof_index("rh_THJ1")], 0.22);
  EXPECT_EQ(shadow_release_from_q(m, q), joints);
  EXPECT_THROW(shadow_q_from_release(m, Eigen::VectorXd::Zero(20)), Error);
}

TEST(ShadowBuiltin, KeypointsAndGeometry) {
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  const std::vector<std::string> keypoints = shadow_keypoint_link_names();
  ASSERT_EQ(keypoints.size(), 16u);
  EXPECT_EQ(keypoints[0], "rh_wrist");
  EXPECT_EQ(keypoints[1], "rh_thtip");
  EXPECT_EQ(keypoints[2], "rh_thmiddle");
  EXPECT_EQ(keypoints[3], "rh_thproximal");
  EXPECT_EQ(keypoints[4], "rh_fftip");
  EXPECT_EQ(keypoints[15], "rh_lfproximal");
  for (const std::string& k : keypoints) EXPECT_GE(m.find_link(k), 0) << k;
  for (const std::string& k : shadow_fingertip_link_names()) EXPECT_GE(m.find_link(k), 0) << k;
  // Own geometry, sized like the real links (m, link frames): the palm block and a proximal.
  const auto box_of = [&](const std::string& link) { return link_box(m, link); };
  const Eigen::Vector3f palm = box_of("rh_palm").sizes();
  EXPECT_NEAR(palm.x(), 0.084f, 0.015f);
  EXPECT_NEAR(palm.y(), 0.022f, 0.008f);
  EXPECT_NEAR(palm.z(), 0.095f, 0.01f);
  const Eigen::AlignedBox3f proximal = box_of("rh_ffproximal");
  EXPECT_NEAR(proximal.sizes().x(), 0.020f, 0.002f);
  EXPECT_NEAR(proximal.max().z(), 0.055f, 0.005f);
  EXPECT_GT(box_of("rh_forearm").sizes().z(), 0.15f);
  // Every link with a body has geometry; no third-party file is read.
  for (const RobotLink& l : m.links()) {
    if (l.name.ends_with("tip") || l.name == "rh_thhub") continue;
    EXPECT_FALSE(l.visuals.empty()) << l.name;
    for (const LinkVisual& v : l.visuals) EXPECT_EQ(v.source.find('/'), std::string::npos);
  }
}

}  // namespace
}  // namespace transteleop
