#include "render/robot_loader.h"

#include "core/error.h"
#include "core/text_match.h"
#include "render/shadow_builtin.h"

namespace transteleop {

std::vector<std::string> builtin_robot_names() { return {kShadowBuiltinSpec}; }

RobotModel load_robot_model(const std::string& spec, const RobotLoadOptions& options) {
  const std::string kBuiltin = "builtin:";
  if (spec.rfind(kBuiltin, 0) != 0) return load_urdf_file(spec, options);
  if (spec == kShadowBuiltinSpec) {
    // Generated text, no files: relative paths (there are none) would start at the cwd.
    return load_urdf_string(shadow_e_right_urdf(), "", spec, options);
  }
  const std::vector<std::string> names = builtin_robot_names();
  std::string valid;
  for (const std::string& n : names) valid += (valid.empty() ? "" : ", ") + n;
  throw Error(str("unknown built-in robot model '", spec, "'", did_you_mean(spec, names),
                  "; valid built-in models: ", valid, " (or give a URDF file path)"));
}

}  // namespace transteleop
