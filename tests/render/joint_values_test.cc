#include "render/joint_values.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"
#include "render/urdf_loader.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(JointValues, ClampWarnsPerJointAndStrictRejects) {
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_dofs());
  const int ffj2 = m.dof_index("rh_FFJ2");
  const int thj5 = m.dof_index("rh_THJ5");
  q[ffj2] = 2.0;   // limits [0, pi/2]
  q[thj5] = -1.5;  // limits [-pi/3, pi/3]
  {
    Eigen::VectorXd strict = q;
    try {
      enforce_joint_limits(m, LimitMode::kStrict, &strict);
      FAIL() << "strict mode accepted an out-of-limit value";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_TRUE(has(what, "rh_FFJ2")) << what;  // the first offending coordinate
      EXPECT_TRUE(has(what, "value 2")) << what;
      EXPECT_TRUE(has(what, "[0, 1.5708]")) << what;
    }
    EXPECT_EQ(strict, q) << "strict mode must not modify q";
  }
  const std::vector<std::string> warnings = enforce_joint_limits(m, LimitMode::kClamp, &q);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_TRUE(has(warnings[0], "rh_FFJ2") && has(warnings[0], "clamped")) << warnings[0];
  EXPECT_TRUE(has(warnings[1], "rh_THJ5")) << warnings[1];
  EXPECT_DOUBLE_EQ(q[ffj2], m.upper_limits()[ffj2]);
  EXPECT_DOUBLE_EQ(q[thj5], m.lower_limits()[thj5]);
  // Now inside: no warnings, no change, also in strict mode.
  const Eigen::VectorXd clamped = q;
  EXPECT_TRUE(enforce_joint_limits(m, LimitMode::kStrict, &q).empty());
  EXPECT_EQ(q, clamped);
  // Not a number is an error in both modes.
  q[ffj2] = std::nan("");
  EXPECT_THROW(enforce_joint_limits(m, LimitMode::kClamp, &q), Error);
}

TEST(JointValues, NeutralConfigurationIsZeroClampedIntoTheLimits) {
  const RobotModel m = load_urdf_string(
      "<robot name='r'><link name='a'/><link name='b'/><link name='c'/>"
      "<joint name='lifted' type='prismatic'><parent link='a'/><child link='b'/>"
      "<limit lower='0.1' upper='0.3' effort='1' velocity='1'/></joint>"
      "<joint name='free' type='continuous'><parent link='b'/><child link='c'/></joint></robot>",
      "", "r.urdf");
  const Eigen::VectorXd q = neutral_configuration(m);
  EXPECT_EQ(q, Eigen::Vector2d(0.1, 0.0));
}

TEST(JointValues, ParsesAssignmentsAndNamesTheClosestJoint) {
  const std::vector<JointAssignment> a = parse_joint_assignments(" rh_FFJ3 = 0.5, rh_FFJ2=-1e-1,");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].joint, "rh_FFJ3");
  EXPECT_EQ(a[0].value, 0.5);
  EXPECT_EQ(a[1].value, -0.1);
  EXPECT_TRUE(parse_joint_assignments("").empty());
  EXPECT_THROW(parse_joint_assignments("rh_FFJ3"), Error);
  EXPECT_THROW(parse_joint_assignments("rh_FFJ3=abc"), Error);
  EXPECT_THROW(parse_joint_assignments("=1"), Error);

  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  const Eigen::VectorXd q = joint_vector_from_assignments(m, a);
  EXPECT_EQ(q[m.dof_index("rh_FFJ3")], 0.5);
  EXPECT_EQ(q[m.dof_index("rh_FFJ2")], -0.1);  // not clamped here
  EXPECT_EQ(q[m.dof_index("rh_MFJ3")], 0.0);
  for (const auto& [typed, closest] : std::vector<std::pair<std::string, std::string>>{
           {"FFJ3", "rh_FFJ3"}, {"rh_ffj3", "rh_FFJ3"}, {"rh_THJ6", "rh_THJ5"}}) {
    try {
      joint_vector_from_assignments(m, {{typed, 0.1}});
      FAIL() << "accepted unknown joint " << typed;
    } catch (const Error& e) {
      EXPECT_TRUE(has(e.what(), "did you mean '" + closest + "'")) << e.what();
    }
  }
}

}  // namespace
}  // namespace transteleop
