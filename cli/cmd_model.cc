// transteleop model info MODEL [--joints NAME=VAL,...] [--package-path DIR]... [--strict]
#include <cstdio>
#include <string>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "core/text_match.h"
#include "render/joint_values.h"
#include "render/model_info.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"

namespace transteleop {
namespace {

int run_model_info(int argc, char** argv) {
  ArgParser p("transteleop model info",
              "Print a robot model's joints (type, limits, axis, parent/child) and every link's "
              "pose (position, quaternion wxyz, rpy) at the given joint values, as JSON.");
  p.positional("MODEL", str(kShadowBuiltinSpec, " or a URDF file path"));
  p.option("joints", "NAME=VAL,...",
           "joint values in rad (m for prismatic joints); unset joints are 0 (clamped into "
           "their limits)");
  p.repeated("package-path", "DIR",
             "where package:// URIs are looked up (before $ROS_PACKAGE_PATH): a directory holding "
             "packages, or a package directory itself");
  p.flag("strict", "reject joint values outside the limits instead of clamping them");
  p.flag("no-meshes", "do not read mesh files (kinematics only)");
  p.epilog(
      "Example:\n  transteleop model info builtin:shadow_e_right --joints rh_FFJ3=0.5,"
      "rh_FFJ2=0.3\nWarnings (clamped values) go to stderr and into the JSON.");
  if (!p.parse(argc, argv)) return p.exit_code();

  RobotLoadOptions options;
  options.package_path = p.all("package-path");
  options.load_meshes = !p.flag_set("no-meshes");
  const RobotModel model = load_robot_model(p.positional_value("MODEL"), options);

  Eigen::VectorXd q =
      joint_vector_from_assignments(model, parse_joint_assignments(p.get("joints")));
  const std::vector<std::string> warnings = enforce_joint_limits(
      model, p.flag_set("strict") ? LimitMode::kStrict : LimitMode::kClamp, &q);
  for (const std::string& w : warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::fputs(model_info_json(model, q, warnings).c_str(), stdout);
  return 0;
}

}  // namespace

int run_model_command(int argc, char** argv) {
  const std::string usage =
      "Usage: transteleop model info MODEL [--joints NAME=VAL,...] [--package-path DIR]... "
      "[--strict]\nRun 'transteleop model info --help' for details.\n";
  if (argc < 1 || std::string(argv[0]) == "--help" || std::string(argv[0]) == "-h") {
    std::fputs(usage.c_str(), argc < 1 ? stderr : stdout);
    return argc < 1 ? 2 : 0;
  }
  const std::string action = argv[0];
  if (action == "info") return run_model_info(argc - 1, argv + 1);
  std::fprintf(stderr, "transteleop model: unknown action '%s'%s\n%s", action.c_str(),
               did_you_mean(action, {"info"}).c_str(), usage.c_str());
  return 2;
}

}  // namespace transteleop
