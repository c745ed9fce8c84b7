// Loading robot models: the tree, coordinates and mimic joints of a URDF, mesh references
// (package://, relative, file://) and every bad-input path of the loader.
#include "render/robot_model.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "render/package_resolver.h"
#include "render/robot_loader.h"
#include "render/urdf_loader.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

using testing_support::TempDir;
using testing_support::tiny_urdf;

// The message of the Error that `load` throws; fails the test when it does not throw.
template <typename Load>
std::string error_of(Load load) {
  try {
    load();
  } catch (const Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no Error thrown";
  return "";
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// tiny_urdf() with one more revolute joint, 'bad', that mimics the joint named source.
std::string urdf_with_mimic_of(const std::string& source) {
  return tiny_urdf(
      "<link name='extra'/><joint name='bad' type='revolute'><parent link='base'/>"
      "<child link='extra'/><axis xyz='1 0 0'/><limit lower='0' upper='1' effort='1' "
      "velocity='1'/><mimic joint='" + source + "'/></joint>");
}

// Sets an environment variable for one scope and restores the previous value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (had_) {
      ::setenv(name_, old_.c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

TEST(RobotModel, TinyUrdfTreeCoordinatesAndMimics) {
  const RobotModel m = load_urdf_string(tiny_urdf(), "", "tiny.urdf");
  EXPECT_EQ(m.name(), "tiny");
  EXPECT_EQ(m.source(), "tiny.urdf");
  EXPECT_EQ(m.num_links(), 7);
  EXPECT_EQ(m.num_joints(), 6);
  EXPECT_EQ(m.link(0).name, "base");
  // Coordinates in document order (slide is written before shoulder), not tree order.
  EXPECT_EQ(m.dof_names(), (std::vector<std::string>{"slide", "shoulder", "spin"}));
  // Topological: every joint after the joint of its parent link.
  for (int j = 0; j < m.num_joints(); ++j) {
    EXPECT_LT(m.link(m.joint(j).parent_link).parent_joint, j) << m.joint(j).name;
  }
  const RobotJoint& slide = m.joint(m.joint_index("slide"));
  EXPECT_EQ(slide.type, JointType::kPrismatic);
  EXPECT_EQ(slide.lower, 0.0);
  EXPECT_EQ(slide.upper, 0.3);
  EXPECT_EQ(m.link(slide.parent_link).name, "arm");
  EXPECT_EQ(m.link(slide.child_link).name, "slider");

  const RobotJoint& follow = m.joint(m.joint_index("follow"));
  EXPECT_TRUE(follow.is_mimic());
  EXPECT_FALSE(follow.is_actuated());
  EXPECT_EQ(follow.dof, m.dof_index("shoulder"));
  EXPECT_DOUBLE_EQ(follow.multiplier, 0.5);
  EXPECT_DOUBLE_EQ(follow.offset, 0.1);
  // follow2 = 2 * follow - 0.05 = 2 (0.5 a + 0.1) - 0.05 = a + 0.15.
  const RobotJoint& follow2 = m.joint(m.joint_index("follow2"));
  EXPECT_EQ(follow2.mimicked_joint, "follow");
  EXPECT_EQ(follow2.dof, m.dof_index("shoulder"));
  EXPECT_DOUBLE_EQ(follow2.multiplier, 1.0);
  EXPECT_DOUBLE_EQ(follow2.offset, 0.15);

  const RobotJoint& spin = m.joint(m.joint_index("spin"));
  EXPECT_EQ(spin.type, JointType::kContinuous);
  EXPECT_TRUE(spin.axis.isApprox(Eigen::Vector3d::UnitZ()));  // (0, 0, 2) normalised
  EXPECT_EQ(spin.upper, std::numeric_limits<double>::infinity());
  EXPECT_EQ(m.upper_limits()[m.dof_index("spin")], std::numeric_limits<double>::infinity());
  EXPECT_EQ(m.lower_limits()[m.dof_index("slide")], 0.0);
  EXPECT_EQ(m.joint(m.joint_index("tool_mount")).dof, -1);

  // Visuals: primitives tessellated, placed by their <origin>.
  const RobotLink& arm = m.link(m.link_index("arm"));
  ASSERT_EQ(arm.visuals.size(), 1u);
  EXPECT_TRUE(arm.visuals[0].T_link_visual.translation().isApprox(Eigen::Vector3d(0.1, 0, 0)));
  EXPECT_EQ(arm.visuals[0].mesh->vertices.size(), 8u);
}

TEST(RobotModel, LookupsNameTheClosestValidName) {
  const RobotModel m = load_urdf_string(tiny_urdf(), "", "tiny.urdf");
  EXPECT_EQ(m.find_joint("nope"), -1);
  EXPECT_EQ(m.find_dof("follow"), -1);  // a mimic has no coordinate of its own
  EXPECT_TRUE(has(error_of([&] { m.dof_index("shouldr"); }), "did you mean 'shoulder'"));
  EXPECT_TRUE(has(error_of([&] { m.link_index("fingr"); }), "did you mean 'finger'"));
  const std::string mimic = error_of([&] { m.dof_index("follow"); });
  EXPECT_TRUE(has(mimic, "mimics 'shoulder'")) << mimic;
  EXPECT_TRUE(has(error_of([&] { m.dof_index("tool_mount"); }), "fixed"));
}

TEST(RobotModel, JointOrderScanSkipsCommentsAndNestedJoints) {
  const std::string xml = R"(<robot name="r">
  <!-- <joint name="commented"/> -->
  <joint name="b" type="fixed"><parent link="x"/><child link="y"/></joint>
  <transmission name="t"><joint name="not_top_level"/></transmission>
  <joint type="fixed" name='a' ><parent link="y"/><child link="z"/></joint>
  <gazebo><joint name="also_nested"/></gazebo>
  <joint name="c" type="fixed"/>
</robot>)";
  EXPECT_EQ(urdf_joint_order(xml), (std::vector<std::string>{"b", "a", "c"}));
}

TEST(RobotModel, MalformedUrdfNamesTheFileAndUrdfdomsComplaint) {
  TempDir dir("malformed");
  // Not XML at all.
  const std::string broken = dir.write("broken.urdf", "<robot name='x'><link name='a'>");
  const std::string e1 = error_of([&] { load_robot_model(broken); });
  EXPECT_TRUE(has(e1, broken)) << e1;
  EXPECT_TRUE(has(e1, "urdfdom")) << e1;
  EXPECT_FALSE(has(e1, "(no message)")) << e1;
  // Well-formed XML, invalid model: a joint to a link that does not exist.
  const std::string dangling =
      dir.write("dangling.urdf",
                "<robot name='x'><link name='a'/><joint name='j' type='fixed'><parent link='a'/>"
                "<child link='ghost'/></joint></robot>");
  const std::string e2 = error_of([&] { load_robot_model(dangling); });
  EXPECT_TRUE(has(e2, dangling)) << e2;
  EXPECT_TRUE(has(e2, "ghost")) << e2;  // urdfdom's own words name the missing link
  // A missing file.
  const std::string e3 = error_of([&] { load_robot_model(dir.path() + "/none.urdf"); });
  EXPECT_TRUE(has(e3, "none.urdf")) << e3;
}

TEST(RobotModel, UnknownBuiltinListsTheValidOnes) {
  const std::string e = error_of([] { load_robot_model("builtin:shadow_e_left"); });
  EXPECT_TRUE(has(e, "builtin:shadow_e_left")) << e;
  EXPECT_TRUE(has(e, "builtin:shadow_e_right")) << e;
  EXPECT_EQ(builtin_robot_names(), std::vector<std::string>{"builtin:shadow_e_right"});
}

TEST(RobotModel, UnsupportedJointsAndBadMimicsAreRejected) {
  const std::string floating =
      "<robot name='x'><link name='a'/><link name='b'/><joint name='free' type='floating'>"
      "<parent link='a'/><child link='b'/></joint></robot>";
  const std::string e1 = error_of([&] { load_urdf_string(floating, "", "floating.urdf"); });
  EXPECT_TRUE(has(e1, "'free'")) << e1;
  EXPECT_TRUE(has(e1, "floating")) << e1;

  const std::string unknown_source = urdf_with_mimic_of("shouldr");
  const std::string e2 = error_of([&] { load_urdf_string(unknown_source, "", "m.urdf"); });
  EXPECT_TRUE(has(e2, "'bad' mimics 'shouldr'")) << e2;
  EXPECT_TRUE(has(e2, "did you mean 'shoulder'")) << e2;

  const std::string of_fixed = urdf_with_mimic_of("tool_mount");
  EXPECT_TRUE(has(error_of([&] { load_urdf_string(of_fixed, "", "m.urdf"); }), "fixed joint"));

  const std::string cycle =
      "<robot name='x'><link name='a'/><link name='b'/><link name='c'/>"
      "<joint name='j1' type='revolute'><parent link='a'/><child link='b'/><limit lower='0' "
      "upper='1' effort='1' velocity='1'/><mimic joint='j2'/></joint>"
      "<joint name='j2' type='revolute'><parent link='b'/><child link='c'/><limit lower='0' "
      "upper='1' effort='1' velocity='1'/><mimic joint='j1'/></joint></robot>";
  EXPECT_TRUE(has(error_of([&] { load_urdf_string(cycle, "", "c.urdf"); }), "cycle"));

  const std::string inverted =
      "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
      "<parent link='a'/><child link='b'/><limit lower='1' upper='0' effort='1' velocity='1'/>"
      "</joint></robot>";
  EXPECT_TRUE(
      has(error_of([&] { load_urdf_string(inverted, "", "i.urdf"); }), "lower 1 > upper 0"));
}

// A URDF in `dir` whose link "part" has a mesh `filename` (an OBJ written into dir/pkgs/my_pkg).
std::string urdf_with_mesh(const std::string& filename) {
  return "<robot name='m'><link name='base'/><link name='part'><visual><geometry><mesh "
         "filename='" +
         filename +
         "' scale='0.5 0.5 0.5'/></geometry></visual></link><joint name='j' type='fixed'>"
         "<parent link='base'/><child link='part'/></joint></robot>";
}

TEST(RobotModel, MissingMeshNamesTheLinkAndEveryPathTried) {
  TempDir dir("missing_mesh");
  const std::string urdf =
      dir.write("robot.urdf", urdf_with_mesh("package://my_pkg/meshes/part.obj"));
  RobotLoadOptions options;
  options.use_ros_package_path = false;
  options.package_path = {dir.path() + "/a", dir.path() + "/my_pkg"};
  const std::string e = error_of([&] { load_robot_model(urdf, options); });
  EXPECT_TRUE(has(e, "link 'part'")) << e;
  EXPECT_TRUE(has(e, "package://my_pkg/meshes/part.obj")) << e;
  EXPECT_TRUE(has(e, dir.path() + "/a/my_pkg/meshes/part.obj")) << e;
  EXPECT_TRUE(has(e, dir.path() + "/my_pkg/my_pkg/meshes/part.obj")) << e;
  EXPECT_TRUE(has(e, dir.path() + "/my_pkg/meshes/part.obj")) << e;  // dir named like the package
  EXPECT_TRUE(has(e, "--package-path")) << e;
  // A relative path: tried next to the URDF.
  const std::string rel = dir.write("rel.urdf", urdf_with_mesh("meshes/none.stl"));
  const std::string e2 = error_of([&] { load_robot_model(rel, options); });
  EXPECT_TRUE(has(e2, dir.path() + "/meshes/none.stl")) << e2;
  // Without meshes nothing is read.
  options.load_meshes = false;
  EXPECT_EQ(load_robot_model(urdf, options).link(1).visuals.size(), 0u);
}

TEST(RobotModel, PackageUrisResolveThroughTheSearchPath) {
  TempDir dir("package");
  dir.write("pkgs/my_pkg/meshes/part.obj", testing_support::pyramid_obj());
  const std::string urdf =
      dir.write("robot.urdf", urdf_with_mesh("package://my_pkg/meshes/part.obj"));
  const std::string expected = dir.path() + "/pkgs/my_pkg/meshes/part.obj";
  RobotLoadOptions options;
  options.use_ros_package_path = false;
  // 1) the directory holding packages;  2) the package directory itself (named like it).
  for (const std::string& search : {dir.path() + "/pkgs", dir.path() + "/pkgs/my_pkg/"}) {
    SCOPED_TRACE(search);
    options.package_path = {dir.path() + "/elsewhere", search};
    const RobotModel m = load_robot_model(urdf, options);
    const LinkVisual& v = m.link(m.link_index("part")).visuals.at(0);
    EXPECT_EQ(v.source, expected);
    // The URDF scale 0.5 is applied: the pyramid's apex is at z = 0.4 * 0.5.
    EXPECT_NEAR(v.mesh->vertices.size() ? v.mesh->vertices[4].z() : 0.0f, 0.2f, 1e-6f);
  }
  // 3) through ROS_PACKAGE_PATH (colon-separated), after the explicit ones.
  {
    ScopedEnv env("ROS_PACKAGE_PATH", dir.path() + "/nowhere:" + dir.path() + "/pkgs");
    options.package_path = {};
    options.use_ros_package_path = true;
    const RobotModel m = load_robot_model(urdf, options);
    EXPECT_EQ(m.link(m.link_index("part")).visuals.at(0).source, expected);
    options.use_ros_package_path = false;
    EXPECT_THROW(load_robot_model(urdf, options), Error);
  }
  // 4) a package.xml decides over the directory name.
  dir.write("renamed/checkout/package.xml", "<package><name> my_pkg </name></package>");
  dir.write("renamed/checkout/meshes/part.obj", testing_support::pyramid_obj());
  EXPECT_EQ(package_xml_name(dir.path() + "/renamed/checkout"), "my_pkg");
  const ResolvedPath r = resolve_resource_path("package://my_pkg/meshes/part.obj", "",
                                               {dir.path() + "/renamed/checkout"});
  EXPECT_EQ(r.path, dir.path() + "/renamed/checkout/meshes/part.obj");
  dir.write("other/my_pkg/package.xml", "<package><name>not_my_pkg</name></package>");
  dir.write("other/my_pkg/meshes/part.obj", testing_support::pyramid_obj());
  EXPECT_EQ(
      resolve_resource_path("package://my_pkg/meshes/part.obj", "", {dir.path() + "/other/my_pkg"})
          .path,
      "");
  // 5) file:// URIs and absolute paths.
  EXPECT_EQ(resolve_resource_path("file://" + expected, "/ignored", {}).path, expected);
  EXPECT_EQ(resolve_resource_path(expected, "/ignored", {}).path, expected);
  EXPECT_EQ(package_search_path({"a", ""}, "b::c"), (std::vector<std::string>{"a", "b", "c"}));
}

TEST(RobotModel, ShadowUrdfMeshesResolveAndAreSharedBetweenLinks) {
  ASSERT_TRUE(testing_support::shadow_urdf_present());
  const RobotModel m = load_robot_model(testing_support::shadow_urdf_path());
  EXPECT_EQ(m.num_dofs(), 24);
  const auto& ff = m.link(m.link_index("rh_ffdistal")).visuals;
  const auto& lf = m.link(m.link_index("rh_lfdistal")).visuals;
  ASSERT_EQ(ff.size(), 1u);
  ASSERT_EQ(lf.size(), 1u);
  EXPECT_EQ(ff[0].mesh.get(), lf[0].mesh.get()) << "f_distal read twice";
  EXPECT_TRUE(has(ff[0].source, "f_distal_pst.dae"));
  // The same file through package:// (sr_description is a package by its package.xml).
  const std::string shared = std::string(TT_SHARED_DIR) + "/assets/shadow_hand_e3m5";
  for (const std::string& search : {shared, shared + "/sr_description"}) {
    const ResolvedPath r = resolve_resource_path(
        "package://sr_description/meshes/components/f_middle/f_middle_E3M5.dae", "", {search});
    ASSERT_FALSE(r.path.empty()) << search;
    EXPECT_TRUE(std::filesystem::equivalent(
        r.path, shared + "/sr_description/meshes/components/f_middle/f_middle_E3M5.dae"))
        << r.path;
  }
}

}  // namespace
}  // namespace transteleop
