// Forward kinematics against closed-form poses, Jacobians against central finite differences,
// and the mesh instances handed to the renderer.
#include "render/kinematics.h"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "render/robot_loader.h"
#include "render/shadow_builtin.h"
#include "render/urdf_loader.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

using Eigen::AngleAxisd;
using Eigen::Vector3d;
using testing_support::random_configuration;

double max_jacobian_error(const RobotModel& m, int trials, unsigned seed);

Eigen::Matrix3d Rz(double a) { return AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double a) { return AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d Rx(double a) { return AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }

// The tiny robot of robot_test_support.h written out by hand, with a = shoulder, d = slide,
// b = follow = 0.5 a + 0.1, c = follow2 = 2 b - 0.05, s = spin.
struct TinyPoses {
  Vector3d tool, finger, wheel;
  Eigen::Matrix3d R_tool, R_finger, R_wheel;
};
TinyPoses tiny_closed_form(double d, double a, double s) {
  const double b = 0.5 * a + 0.1;
  const double c = 2.0 * b - 0.05;
  TinyPoses p;
  // tool origin in the slider frame: (0.05, 0, 0) + Ry(b) (0, 0, 0.04); the slider frame sits at
  // (0.2, d, 0) in the arm frame, turned by pi/2 about z: (x, y, z) -> (-y, x, z).
  const Vector3d tool_in_slider(0.05 + 0.04 * std::sin(b), 0.0, 0.04 * std::cos(b));
  const Vector3d tool_in_arm(0.2 - tool_in_slider.y(), d + tool_in_slider.x(), tool_in_slider.z());
  p.tool = Vector3d(0, 0, 0.1) +
           Vector3d(std::cos(a) * tool_in_arm.x() - std::sin(a) * tool_in_arm.y(),
                    std::sin(a) * tool_in_arm.x() + std::cos(a) * tool_in_arm.y(), tool_in_arm.z());
  p.R_tool = Rz(a) * Rz(std::numbers::pi / 2) * Ry(b);
  p.finger = p.tool;  // follow2 turns about x at the same origin as the tool mount
  p.R_finger = p.R_tool * Rx(c);
  p.wheel = Vector3d(0, 0.3, 0);
  p.R_wheel = Rz(s);
  return p;
}

TEST(Kinematics, TinyRobotMatchesClosedFormPoses) {
  const RobotModel m = load_urdf_string(testing_support::tiny_urdf(), "", "tiny.urdf");
  ASSERT_EQ(m.dof_names(), (std::vector<std::string>{"slide", "shoulder", "spin"}));
  std::mt19937 rng(7);
  LinkPoses T;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = random_configuration(m.lower_limits(), m.upper_limits(), &rng);
    forward_kinematics(m, q, &T);
    const TinyPoses expected = tiny_closed_form(q[0], q[1], q[2]);
    const Eigen::Isometry3d& tool = T[m.link_index("tool")];
    const Eigen::Isometry3d& finger = T[m.link_index("finger")];
    const Eigen::Isometry3d& wheel = T[m.link_index("wheel")];
    EXPECT_LT((tool.translation() - expected.tool).norm(), 1e-12) << q.transpose();
    EXPECT_LT((tool.linear() - expected.R_tool).norm(), 1e-12) << q.transpose();
    EXPECT_LT((finger.translation() - expected.finger).norm(), 1e-12);
    EXPECT_LT((finger.linear() - expected.R_finger).norm(), 1e-12);
    EXPECT_LT((wheel.translation() - expected.wheel).norm(), 1e-12);
    EXPECT_LT((wheel.linear() - expected.R_wheel).norm(), 1e-12);
    EXPECT_EQ(T[0].translation(), Vector3d::Zero());
    EXPECT_EQ(T[0].linear(), Eigen::Matrix3d::Identity());
  }
}

TEST(Kinematics, ObliqueAxesMatchAngleAxisComposition) {
  // Axes off the coordinate axes take the general (Rodrigues) path; the expected poses are
  // composed with Eigen's AngleAxis, an independent implementation of the rotation.
  const Vector3d a1 = Vector3d(1, 2, 2) / 3.0, a2 = Vector3d(0, 1, 1).normalized();
  const Vector3d a3 = Vector3d(-1, 0, 1).normalized();
  const std::string urdf = R"(<robot name="oblique"><link name="l0"/><link name="l1"/>
    <link name="l2"/><link name="l3"/>
    <joint name="r1" type="revolute"><parent link="l0"/><child link="l1"/>
      <origin xyz="0.1 0 0" rpy="0.3 -0.2 0.1"/><axis xyz="1 2 2"/>
      <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="p2" type="prismatic"><parent link="l1"/><child link="l2"/>
      <origin xyz="0 0.1 0"/><axis xyz="0 1 1"/>
      <limit lower="-0.2" upper="0.2" effort="1" velocity="1"/></joint>
    <joint name="r3" type="continuous"><parent link="l2"/><child link="l3"/>
      <origin xyz="0 0 0.1" rpy="0 0.5 0"/><axis xyz="-1 0 1"/></joint></robot>)";
  const RobotModel m = load_urdf_string(urdf, "", "oblique.urdf");
  std::mt19937 rng(5);
  LinkPoses T;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = random_configuration(m.lower_limits(), m.upper_limits(), &rng);
    forward_kinematics(m, q, &T);
    Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
    E.translate(Vector3d(0.1, 0, 0));
    E.rotate(Rz(0.1) * Ry(-0.2) * Rx(0.3));
    E.rotate(AngleAxisd(q[0], a1));
    E.translate(Vector3d(0, 0.1, 0));
    E.translate(q[1] * a2);
    E.translate(Vector3d(0, 0, 0.1));
    E.rotate(Ry(0.5));
    E.rotate(AngleAxisd(q[2], a3));
    EXPECT_LT((T[3].translation() - E.translation()).norm(), 1e-12);
    EXPECT_LT((T[3].linear() - E.linear()).norm(), 1e-12);
  }
  EXPECT_LT(max_jacobian_error(m, 20, 6), 1e-8);
}

TEST(Kinematics, ForwardKinematicsReusesTheCallersBuffer) {
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  LinkPoses T;
  forward_kinematics(m, Eigen::VectorXd::Zero(m.num_dofs()), &T);
  ASSERT_EQ(static_cast<int>(T.size()), m.num_links());
  const Eigen::Isometry3d* data = T.data();
  forward_kinematics(m, Eigen::VectorXd::Constant(m.num_dofs(), 0.1), &T);
  EXPECT_EQ(T.data(), data) << "the pose buffer was reallocated";
  Eigen::Matrix3Xd J;
  point_jacobian(m, T, m.link_index("rh_fftip"), Vector3d::Zero(), &J);
  const double* j_data = J.data();
  point_jacobian(m, T, m.link_index("rh_thtip"), Vector3d(0, 0, 0.01), &J);
  EXPECT_EQ(J.data(), j_data) << "the Jacobian was reallocated";
}

// Largest |entry|, as a plain loop: GCC 12 reports a false maybe-uninitialized inside the
// AVX-512 intrinsics of Eigen's cwiseAbs().maxCoeff() with -march=native.
double max_abs(const Eigen::Matrix3Xd& M) {
  double worst = 0.0;
  for (int c = 0; c < M.cols(); ++c) {
    for (int r = 0; r < 3; ++r) worst = std::max(worst, std::abs(M(r, c)));
  }
  return worst;
}

// Central differences of a 3-vector function of q, (3, n_dof).
template <typename F>
Eigen::Matrix3Xd numeric_jacobian(const Eigen::VectorXd& q, F f) {
  const double h = 1e-6;
  Eigen::Matrix3Xd J(3, q.size());
  for (int i = 0; i < q.size(); ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += h;
    minus[i] -= h;
    J.col(i) = (f(plus) - f(minus)) / (2 * h);
  }
  return J;
}

// Checks point and direction Jacobians of every link against central differences at random
// configurations and random points / directions on the link; returns the largest error seen.
double max_jacobian_error(const RobotModel& m, int trials, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  LinkPoses T, T_f;
  Eigen::Matrix3Xd J;
  double worst = 0.0;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q = random_configuration(m.lower_limits(), m.upper_limits(), &rng);
    forward_kinematics(m, q, &T);
    for (int link = 0; link < m.num_links(); ++link) {
      const Vector3d p_link(0.05 * unit(rng), 0.05 * unit(rng), 0.05 * unit(rng));
      const Vector3d d_link = Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
      point_jacobian(m, T, link, p_link, &J);
      const Eigen::Matrix3Xd Jp = numeric_jacobian(q, [&](const Eigen::VectorXd& x) {
        forward_kinematics(m, x, &T_f);
        return Vector3d(T_f[link] * p_link);
      });
      worst = std::max(worst, max_abs(J - Jp));
      direction_jacobian(m, T, link, d_link, &J);
      const Eigen::Matrix3Xd Jd = numeric_jacobian(q, [&](const Eigen::VectorXd& x) {
        forward_kinematics(m, x, &T_f);
        return Vector3d(T_f[link].linear() * d_link);
      });
      worst = std::max(worst, max_abs(J - Jd));
    }
  }
  return worst;
}

TEST(Kinematics, JacobiansMatchFiniteDifferencesOnTheTinyRobot) {
  // Prismatic, revolute, continuous and two chained mimic joints (their columns add into the
  // shoulder's).
  const RobotModel m = load_urdf_string(testing_support::tiny_urdf(), "", "tiny.urdf");
  EXPECT_LT(max_jacobian_error(m, 50, 11), 1e-8);
}

TEST(Kinematics, JacobiansMatchFiniteDifferencesOnTheShadowHand) {
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  EXPECT_LT(max_jacobian_error(m, 10, 12), 1e-8);
}

TEST(Kinematics, TheFiniteDifferenceCheckDetectsAMissingMimicContribution) {
  // Without the mimic joints' share the Jacobian of the tool point is wrong, and the check sees
  // it: the same comparison as above, with the follow/follow2 terms removed by hand.
  const RobotModel m = load_urdf_string(testing_support::tiny_urdf(), "", "tiny.urdf");
  const Eigen::VectorXd q = Eigen::Vector3d(0.1, 0.7, 0.2);
  LinkPoses T, T_f;
  forward_kinematics(m, q, &T);
  const int tool = m.link_index("tool");
  Eigen::Matrix3Xd J;
  point_jacobian(m, T, tool, Vector3d::Zero(), &J);
  const RobotJoint& follow = m.joint(m.joint_index("follow"));
  const Eigen::Isometry3d& T_follower = T[follow.child_link];
  const Vector3d a = T_follower.linear() * follow.axis;
  Eigen::Matrix3Xd J_wrong = J;
  J_wrong.col(follow.dof) -=
      follow.multiplier * a.cross(T[tool].translation() - T_follower.translation());
  const Eigen::Matrix3Xd Jn = numeric_jacobian(q, [&](const Eigen::VectorXd& x) {
    forward_kinematics(m, x, &T_f);
    return Vector3d(T_f[tool].translation());
  });
  EXPECT_LT(max_abs(J - Jn), 1e-8);
  EXPECT_GT(max_abs(J_wrong - Jn), 1e-3);
}

TEST(Kinematics, MeshInstancesPlaceEveryVisualInTheWorld) {
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  std::mt19937 rng(3);
  const Eigen::VectorXd q = random_configuration(m.lower_limits(), m.upper_limits(), &rng);
  LinkPoses T;
  forward_kinematics(m, q, &T);
  Eigen::Isometry3d T_world_root = Eigen::Isometry3d::Identity();
  T_world_root.linear() = Rz(0.3) * Rx(-0.2);
  T_world_root.translation() = Vector3d(0.1, -0.2, 0.3);
  const std::vector<MeshInstance> instances = robot_mesh_instances(m, T, T_world_root);
  size_t expected = 0;
  for (const RobotLink& l : m.links()) expected += l.visuals.size();
  ASSERT_EQ(instances.size(), expected);
  ASSERT_GT(expected, 20u);
  size_t k = 0;
  for (int l = 0; l < m.num_links(); ++l) {
    for (const LinkVisual& v : m.link(l).visuals) {
      EXPECT_EQ(instances[k].mesh, v.mesh.get());
      const Eigen::Isometry3d T_expected = T_world_root * T[l] * v.T_link_visual;
      EXPECT_LT((instances[k].T_world_mesh.matrix().cast<double>() - T_expected.matrix()).norm(),
                1e-6);
      ++k;
    }
  }
  // The refilling overload reuses the vector.
  std::vector<MeshInstance> reused = instances;
  const MeshInstance* data = reused.data();
  robot_mesh_instances(m, T, T_world_root, &reused);
  EXPECT_EQ(reused.data(), data);
  EXPECT_EQ(reused.size(), instances.size());
}

}  // namespace
}  // namespace transteleop
