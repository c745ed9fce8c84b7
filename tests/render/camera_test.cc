#include "render/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/error.h"
#include "render/human_hand_skinning.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"
#include "tests/render/human_hand_test_support.h"

namespace transteleop {
namespace {

// Runs fn, expects an Error whose message contains every one of `parts`.
template <typename Fn>
void expect_error_naming(Fn fn, std::initializer_list<const char*> parts) {
  try {
    fn();
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    for (const char* part : parts)
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "message '" << e.what() << "' lacks '" << part << "'";
  }
}

Camera simple_camera() {
  Camera camera;
  camera.intrinsics = {500.0, 510.0, 319.5, 239.5, 640, 480};
  return camera;
}

TEST(CameraTest, ValidationNamesFieldAndValue) {
  EXPECT_NO_THROW(validate_camera(simple_camera()));
  Camera c = simple_camera();
  c.intrinsics.fx_px = 0.0;
  expect_error_naming([&] { validate_camera(c); }, {"fx_px", "0"});
  c = simple_camera();
  c.intrinsics.fy_px = -3.0;
  expect_error_naming([&] { validate_camera(c); }, {"fy_px", "-3"});
  c = simple_camera();
  c.intrinsics.width_px = 0;
  expect_error_naming([&] { validate_camera(c); }, {"width_px", "0"});
  c = simple_camera();
  c.intrinsics.height_px = -480;
  expect_error_naming([&] { validate_camera(c); }, {"height_px", "-480"});
  c = simple_camera();
  c.intrinsics.cx_px = std::numeric_limits<double>::quiet_NaN();
  expect_error_naming([&] { validate_camera(c); }, {"cx_px", "nan"});
  c = simple_camera();
  c.intrinsics.fx_px = std::numeric_limits<double>::infinity();
  expect_error_naming([&] { validate_camera(c); }, {"fx_px", "inf"});
  c = simple_camera();
  c.T_world_camera.translation().y() = std::numeric_limits<double>::infinity();
  expect_error_naming([&] { validate_camera(c, "my cam"); }, {"my cam", "T_world_camera(1,3)"});
  c = simple_camera();
  c.T_world_camera.linear() *= 2.0;  // a scale is not a rotation
  expect_error_naming([&] { validate_camera(c); }, {"rotation"});
}

TEST(CameraTest, ProjectUnprojectRoundTrip) {
  const Camera c = simple_camera();
  const Eigen::Vector3d p(0.1, -0.2, 0.8);
  const Eigen::Vector2d uv = project_px(c.intrinsics, p);
  EXPECT_NEAR(uv.x(), 500.0 * 0.1 / 0.8 + 319.5, 1e-12);
  EXPECT_NEAR(uv.y(), 510.0 * -0.2 / 0.8 + 239.5, 1e-12);
  EXPECT_TRUE(unproject_m(c.intrinsics, uv, 0.8).isApprox(p, 1e-12));
}

TEST(CameraTest, LookAtPointsZAtTargetAndYDown) {
  const Eigen::Vector3d eye(1.0, 2.0, 3.0), target(1.5, 2.0, 3.0), up(0.0, 0.0, 1.0);
  const Eigen::Isometry3d T = look_at(eye, target, up);
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d(1, 0, 0), 1e-12));
  EXPECT_TRUE(T.linear().col(1).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));  // y down = -up
  EXPECT_TRUE(T.linear().col(0).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));  // right
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  Camera c = simple_camera();
  c.T_world_camera = T;
  double z = 0.0;
  const Eigen::Vector2d uv = project_world_px(c, target, &z);
  EXPECT_NEAR(uv.x(), c.intrinsics.cx_px, 1e-9);
  EXPECT_NEAR(uv.y(), c.intrinsics.cy_px, 1e-9);
  EXPECT_NEAR(z, 0.5, 1e-12);
  // A point above the target appears above the image centre (smaller v).
  EXPECT_LT(project_world_px(c, target + Eigen::Vector3d(0, 0, 0.1)).y(), c.intrinsics.cy_px);

  expect_error_naming([&] { look_at(eye, eye, up); }, {"eye and target"});
  expect_error_naming([&] { look_at(eye, eye + up, up); }, {"parallel"});
}

TEST(CameraTest, GazeboOpticalFrame) {
  const Eigen::Isometry3d T = T_gazebo_link_optical();
  EXPECT_TRUE((T.linear() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE((T.linear() * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE((T.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
}

TEST(CameraTest, RpyMatchesUrdfConvention) {
  // yaw 90 deg maps x to y; roll 90 deg maps y to z; R = Rz Ry Rx applies roll first.
  const Eigen::Isometry3d yaw = pose_from_xyz_rpy({1, 2, 3}, {0, 0, M_PI / 2});
  EXPECT_TRUE((yaw.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(yaw.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  const Eigen::Isometry3d both = pose_from_xyz_rpy({0, 0, 0}, {M_PI / 2, 0, M_PI / 2});
  // Rx(90) y -> z, then Rz(90) leaves z.
  EXPECT_TRUE((both.linear() * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(CameraTest, FrontalRobotCameraSeesTheShadowHand) {
  const Camera c = frontal_robot_camera();
  EXPECT_NO_THROW(validate_camera(c));
  EXPECT_NEAR(c.intrinsics.fx_px, 554.255, 1e-3);
  EXPECT_EQ(c.intrinsics.width_px, 640);
  // Looks along world +y (yaw 1.57 rad) with world z up in the image.
  EXPECT_NEAR(c.T_world_camera.linear().col(2).y(), 1.0, 1e-5);
  EXPECT_NEAR(c.T_world_camera.linear().col(1).z(), -1.0, 1e-5);
  EXPECT_TRUE(c.T_world_camera.translation().isApprox(Eigen::Vector3d(0, -0.5, 0.35)));
  // docs/paper_facts.md section 7: zero-pose palm (0, -0.010, 0.247) and fftip (0.033, -0.010, 0.438).
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, -0.010, 0.247), Eigen::Vector3d(0.033, -0.010, 0.438)}) {
    double z = 0.0;
    const Eigen::Vector2d uv = project_world_px(c, p, &z);
    EXPECT_NEAR(z, 0.49, 0.01);
    EXPECT_GT(uv.x(), 50);
    EXPECT_LT(uv.x(), 590);
    EXPECT_GT(uv.y(), 50);
    EXPECT_LT(uv.y(), 430);
  }
  // Seen from y = -0.5 looking toward +y with z up, world +x is to the right of the image.
  EXPECT_GT(project_world_px(c, {0.033, 0, 0.35}).x(), c.intrinsics.cx_px + 20);
  // Fingertips above the palm in the image.
  EXPECT_LT(project_world_px(c, {0, -0.01, 0.438}).y(), project_world_px(c, {0, -0.01, 0.247}).y());
}

TEST(CameraTest, Sr300Intrinsics) {
  const CameraIntrinsics k = sr300_depth_intrinsics();
  EXPECT_DOUBLE_EQ(k.fx_px, 475.066);
  EXPECT_DOUBLE_EQ(k.fy_px, 475.066);
  EXPECT_DOUBLE_EQ(k.cx_px, 315.945);
  EXPECT_DOUBLE_EQ(k.cy_px, 245.287);
  EXPECT_NO_THROW(validate_intrinsics(k));
}

TEST(CameraTest, ForearmCameraLooksAtTheTargetFromTheMountDistance) {
  const ForearmCameraMount mount;
  const Eigen::Isometry3d T = T_wrist_camera(mount);
  EXPECT_NEAR((T.translation() - mount.target_wrist_m).norm(), mount.distance_m, 1e-12);
  Camera c;
  c.intrinsics = sr300_depth_intrinsics();
  c.T_world_camera = T;  // world = wrist frame here
  const Eigen::Vector2d uv = project_world_px(c, mount.target_wrist_m);
  EXPECT_NEAR(uv.x(), c.intrinsics.cx_px, 1e-9);
  EXPECT_NEAR(uv.y(), c.intrinsics.cy_px, 1e-9);
  // Camera on the palm side (+y) and beyond the target toward the fingers (+z).
  EXPECT_GT(T.translation().y(), 0.2);
  EXPECT_GT(T.translation().z(), mount.target_wrist_m.z());
}

TEST(CameraTest, ForearmMountAnglesAndValidation) {
  ForearmCameraMount frontal;
  frontal.elevation_rad = M_PI / 2;
  const Eigen::Isometry3d T = T_wrist_camera(frontal);
  // Straight in front of the palm: the camera looks along -y (at the palm), image up = distal (+z).
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  EXPECT_TRUE(T.linear().col(1).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  ForearmCameraMount along = frontal;
  along.elevation_rad = 0.0;  // beyond the fingertips, looking back along the hand
  EXPECT_TRUE(T_wrist_camera(along).linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
  EXPECT_TRUE(T_wrist_camera(along).linear().col(1).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  ForearmCameraMount rolled = frontal;
  rolled.roll_rad = M_PI / 2;
  EXPECT_TRUE(T_wrist_camera(rolled).linear().col(0).isApprox(T.linear().col(1), 1e-12));
  ForearmCameraMount turned = frontal;
  turned.azimuth_rad = M_PI / 2;  // camera on the +x side
  EXPECT_GT(T_wrist_camera(turned).translation().x(), 0.3);

  ForearmCameraMount bad;
  bad.distance_m = 0.0;
  expect_error_naming([&] { T_wrist_camera(bad); }, {"distance_m", "0"});
  bad = ForearmCameraMount();
  bad.elevation_rad = std::numeric_limits<double>::quiet_NaN();
  expect_error_naming([&] { T_wrist_camera(bad); }, {"elevation_rad"});
}

// A hand pose with every angle drawn uniformly from its limits (seeded).
HandPose random_hand_pose(std::mt19937_64* rng, const Eigen::Isometry3d& T_world_wrist) {
  HandPose pose;
  for (int i = 0; i < kNumHandDofs; ++i) {
    const AngleRange range = hand_dof_limits(static_cast<HandDof>(i));
    pose.angles_rad[i] = std::uniform_real_distribution<double>(range.lower_rad, range.upper_rad)(*rng);
  }
  pose.scale = std::uniform_real_distribution<double>(kMinHandScale, kMaxHandScale)(*rng);
  pose.T_world_wrist = T_world_wrist;
  return pose;
}

// Every keypoint and mesh vertex of the hand in front of the camera, inside the SR300 range and
// the crop's 450 mm cut-off, and inside the image with a margin.
void expect_hand_in_view(const Camera& camera, const PosedHand& posed, const std::string& label) {
  double z_min = 1e9, z_max = -1e9;
  Eigen::AlignedBox2d box;
  for (const Eigen::Vector3f& v : posed.mesh.vertices) {
    double z = 0.0;
    box.extend(project_world_px(camera, v.cast<double>(), &z));
    z_min = std::min(z_min, z);
    z_max = std::max(z_max, z);
  }
  for (const Eigen::Vector3d& p : posed.keypoints_world_m) box.extend(project_world_px(camera, p));
  EXPECT_GT(z_min, 0.2) << label;
  EXPECT_LT(z_max, 0.45) << label;
  EXPECT_GT(box.min().x(), 20) << label;
  EXPECT_GT(box.min().y(), 20) << label;
  EXPECT_LT(box.max().x(), camera.intrinsics.width_px - 20) << label;
  EXPECT_LT(box.max().y(), camera.intrinsics.height_px - 20) << label;
}

TEST(CameraTest, ForearmCameraSeesTheHumanHandInEveryPose) {
  for (HandSide side : {HandSide::kRight, HandSide::kLeft}) {
    const HumanHandModel* model = testing_support::generic_hand(side);
    ASSERT_NE(model, nullptr);
    // The camera moves with the wrist, so any wrist pose gives the same image.
    const Eigen::Isometry3d T_world_wrist = pose_from_xyz_rpy({0.3, -0.2, 1.1}, {0.4, -0.3, 1.2});
    const Camera camera = forearm_human_camera(T_world_wrist);
    EXPECT_NO_THROW(validate_camera(camera));
    PosedHand posed;
    HandPose bind;
    bind.T_world_wrist = T_world_wrist;
    pose_human_hand(*model, bind, &posed);
    expect_hand_in_view(camera, posed, "bind pose");
    // Fingers point up in the image: the middle fingertip well above the wrist.
    const auto& k = posed.keypoints_world_m;
    EXPECT_LT(project_world_px(camera, k[static_cast<int>(BigHandKeypoint::kMTIP)]).y(),
              project_world_px(camera, k[static_cast<int>(BigHandKeypoint::kWrist)]).y() - 80);
    std::mt19937_64 rng(7);
    for (int i = 0; i < 40; ++i) {
      pose_human_hand(*model, random_hand_pose(&rng, T_world_wrist), &posed);
      expect_hand_in_view(camera, posed, "random pose " + std::to_string(i));
    }
  }
}

TEST(CameraTest, FrontalRobotCameraSeesTheShadowHandInEveryPose) {
  const RobotModel robot = load_robot_model("builtin:shadow_e_right");
  const Camera camera = frontal_robot_camera();
  std::vector<int> keypoint_links;
  for (const std::string& name : shadow_keypoint_link_names()) keypoint_links.push_back(robot.link_index(name));
  std::mt19937_64 rng(3);
  LinkPoses T_root_link;
  for (int i = 0; i < 30; ++i) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(robot.num_dofs());
    if (i > 0)
      for (int d = 0; d < robot.num_dofs(); ++d)
        q[d] = std::uniform_real_distribution<double>(robot.lower_limits()[d], robot.upper_limits()[d])(rng);
    forward_kinematics(robot, q, &T_root_link);
    for (int link : keypoint_links) {
      double z = 0.0;
      const Eigen::Vector2d uv = project_world_px(camera, T_root_link[link].translation(), &z);
      EXPECT_GT(z, 0.35) << robot.link(link).name;
      EXPECT_LT(z, 0.65) << robot.link(link).name;
      EXPECT_GT(uv.x(), 20) << robot.link(link).name;
      EXPECT_LT(uv.x(), 620) << robot.link(link).name;
      EXPECT_GT(uv.y(), 20) << robot.link(link).name;
      EXPECT_LT(uv.y(), 460) << robot.link(link).name;
    }
  }
}

}  // namespace
}  // namespace transteleop
