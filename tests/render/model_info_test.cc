// `transteleop model info`: the JSON it prints and its answers to bad input, through the built
// CLI binary (TT_CLI_BINARY) and through model_info_json directly.
#include "render/model_info.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "render/joint_values.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"
#include "render/urdf_loader.h"
#include "tests/render/robot_test_support.h"

namespace transteleop {
namespace {

using testing_support::TempDir;

struct CliResult {
  int exit_code = -1;
  std::string out, err;
};

// Runs the CLI with `args` (shell-quoted by the caller where needed).
CliResult run_cli(const std::string& args) {
  TempDir dir("cli");
  const std::string out = dir.path() + "/out", err = dir.path() + "/err";
  const std::string command =
      std::string(TT_CLI_BINARY) + " model " + args + " >" + out + " 2>" + err;
  CliResult r;
  const int status = std::system(command.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const auto slurp = [](const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Brackets and braces balance outside strings, and the text is one value: a cheap structural
// check of the hand-written JSON.
bool balanced_json(const std::string& json) {
  std::string stack;
  bool in_string = false;
  for (size_t i = 0; i < json.size(); ++i) {
    const char c = json[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '{' || c == '[') stack.push_back(c);
    if (c == '}' || c == ']') {
      if (stack.empty() || stack.back() != (c == '}' ? '{' : '[')) return false;
      stack.pop_back();
      if (stack.empty() && json.find_first_not_of(" \n", i + 1) != std::string::npos) return false;
    }
  }
  return stack.empty() && !in_string;
}

// The "position_m" of the named link in the printed JSON (a plain search: std::regex trips
// GCC 12's -Wmaybe-uninitialized in sanitizer builds).
Eigen::Vector3d printed_position(const std::string& json, const std::string& link) {
  const size_t entry = json.find("{\"name\": \"" + link + "\", \"parent_joint\"");
  const std::string key = "\"position_m\": [";
  const size_t position = entry == std::string::npos ? entry : json.find(key, entry);
  if (position == std::string::npos) {
    ADD_FAILURE() << "no position for link " << link;
    return Eigen::Vector3d::Constant(std::nan(""));
  }
  const char* p = json.c_str() + position + key.size();
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) {
    char* end = nullptr;
    v[k] = std::strtod(p, &end);
    p = end + 1;  // past the comma (or the closing bracket)
  }
  return v;
}

TEST(ModelInfo, PrintsJointsAndLinkPosesAtTheGivenJoints) {
  const CliResult r =
      run_cli("info builtin:shadow_e_right --joints rh_FFJ3=0.5,rh_THJ5=-0.4,rh_WRJ2=0.1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_TRUE(balanced_json(r.out)) << r.out;
  EXPECT_TRUE(has(r.out, "\"rh_FFJ3\": 0.5")) << r.out;
  EXPECT_TRUE(has(r.out,
                  "{\"name\": \"rh_THJ5\", \"type\": \"revolute\", \"parent\": "
                  "\"rh_palm\", \"child\": \"rh_thbase\""));
  EXPECT_TRUE(has(r.out, "\"axis\": [0, 0, -1], \"lower\": -1.047197551, \"upper\": 1.047197551"));
  // Every keypoint's printed position is FK's, to the printed precision.
  const RobotModel m = load_robot_model(kShadowBuiltinSpec);
  const Eigen::VectorXd q =
      joint_vector_from_assignments(m, {{"rh_FFJ3", 0.5}, {"rh_THJ5", -0.4}, {"rh_WRJ2", 0.1}});
  LinkPoses T;
  forward_kinematics(m, q, &T);
  for (const std::string& link : shadow_keypoint_link_names()) {
    EXPECT_LT((printed_position(r.out, link) - T[m.link_index(link)].translation()).norm(), 1e-8)
        << link;
  }
}

TEST(ModelInfo, ClampsWithAWarningOrRejectsInStrictMode) {
  const CliResult clamped = run_cli("info builtin:shadow_e_right --joints rh_FFJ2=2");
  ASSERT_EQ(clamped.exit_code, 0) << clamped.err;
  EXPECT_TRUE(has(clamped.err, "warning: joint 'rh_FFJ2' value 2")) << clamped.err;
  EXPECT_TRUE(has(clamped.out, "\"rh_FFJ2\": 1.570796327")) << "value not clamped";
  EXPECT_TRUE(has(clamped.out, "clamped to 1.5708")) << "warning missing from the JSON";

  const CliResult strict = run_cli("info builtin:shadow_e_right --joints rh_FFJ2=2 --strict");
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_TRUE(strict.out.empty());
  EXPECT_TRUE(has(strict.err, "'rh_FFJ2' value 2 rad is outside its limits [0, 1.5708]"))
      << strict.err;
}

TEST(ModelInfo, BadInputNamesWhatIsWrong) {
  const CliResult joint = run_cli("info builtin:shadow_e_right --joints rh_FFJ9=0.1");
  EXPECT_EQ(joint.exit_code, 1);
  EXPECT_TRUE(has(joint.err, "'rh_FFJ9'")) << joint.err;
  EXPECT_TRUE(has(joint.err, "did you mean 'rh_FFJ")) << joint.err;

  const CliResult builtin = run_cli("info builtin:shadowhand");
  EXPECT_EQ(builtin.exit_code, 1);
  EXPECT_TRUE(has(builtin.err, "builtin:shadow_e_right")) << builtin.err;

  const CliResult syntax = run_cli("info builtin:shadow_e_right --joints rh_FFJ3");
  EXPECT_EQ(syntax.exit_code, 1);
  EXPECT_TRUE(has(syntax.err, "NAME=VALUE")) << syntax.err;

  const CliResult action = run_cli("inf builtin:shadow_e_right");
  EXPECT_EQ(action.exit_code, 2);
  EXPECT_TRUE(has(action.err, "did you mean 'info'")) << action.err;

  const CliResult help = run_cli("info --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_TRUE(has(help.out + help.err, "--package-path"));
}

TEST(ModelInfo, PackagePathOptionResolvesPackageUris) {
  ASSERT_TRUE(testing_support::shadow_urdf_present());
  TempDir dir("cli_package");
  const std::string urdf =
      dir.write("hand.urdf",
                "<robot name='hand_part'><link name='rh_ffmiddle'><visual><geometry><mesh "
                "filename='package://sr_description/meshes/components/f_middle/f_middle_E3M5.dae' "
                "scale='0.001 0.001 0.001'/></geometry></visual></link></robot>");
  const std::string shared = std::string(TT_SHARED_DIR) + "/assets/shadow_hand_e3m5";
  const CliResult without = run_cli("info " + urdf);
  EXPECT_EQ(without.exit_code, 1);
  EXPECT_TRUE(has(without.err, "link 'rh_ffmiddle'")) << without.err;
  const CliResult with =
      run_cli("info " + urdf + " --package-path /nonexistent --package-path " + shared);
  EXPECT_EQ(with.exit_code, 0) << with.err;
  EXPECT_TRUE(has(with.out, "\"num_visuals\": 1")) << with.out;
  // The real URDF itself (relative mesh paths).
  const CliResult real = run_cli("info " + testing_support::shadow_urdf_path());
  EXPECT_EQ(real.exit_code, 0) << real.err;
  EXPECT_TRUE(has(real.out, "\"root_link\": \"world\""));
}

TEST(ModelInfo, MimicAndContinuousJointsInTheJson) {
  const RobotModel m = load_urdf_string(testing_support::tiny_urdf(), "", "tiny.urdf");
  const std::string json = model_info_json(m, neutral_configuration(m), {"a \"quoted\" warning"});
  EXPECT_TRUE(balanced_json(json)) << json;
  EXPECT_TRUE(has(json,
                  "\"mimic\": {\"joint\": \"follow\", \"coordinate\": \"shoulder\", "
                  "\"multiplier\": 1, \"offset\": 0.15}"))
      << json;
  EXPECT_TRUE(has(json, "\"type\": \"continuous\""));
  EXPECT_TRUE(has(json, "\"lower\": null, \"upper\": null"));  // infinite limits
  EXPECT_TRUE(has(json, "\"a \\\"quoted\\\" warning\""));
  EXPECT_TRUE(has(json, "\"parent_joint\": null"));  // the root link
}

}  // namespace
}  // namespace transteleop
