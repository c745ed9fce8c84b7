#include "render/joint_values.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "core/error.h"

namespace transteleop {
namespace {

constexpr double kLimitTolerance = 1e-9;  // rad or m

std::string_view trim(std::string_view s) {
  const size_t first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const size_t last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

}  // namespace

Eigen::VectorXd neutral_configuration(const RobotModel& model) {
  // A plain loop: GCC 12 reports a false maybe-uninitialized inside the AVX-512 intrinsics that
  // Eigen's cwiseMax/cwiseMin use with -march=native.
  Eigen::VectorXd q(model.num_dofs());
  for (int i = 0; i < model.num_dofs(); ++i) {
    q[i] = std::clamp(0.0, model.lower_limits()[i], model.upper_limits()[i]);
  }
  return q;
}

std::vector<std::string> enforce_joint_limits(const RobotModel& model, LimitMode mode,
                                              Eigen::VectorXd* q) {
  TT_CHECK(q->size() == model.num_dofs(), "q has ", q->size(), " values, model has ",
           model.num_dofs());
  std::vector<std::string> warnings;
  for (int i = 0; i < model.num_dofs(); ++i) {
    const RobotJoint& joint = model.dof_joint(i);
    const double value = (*q)[i];
    const char* unit = joint.type == JointType::kPrismatic ? "m" : "rad";
    if (!std::isfinite(value)) {
      throw Error(str("joint '", joint.name, "' has value ", value, "; expected a finite ", unit,
                      " value in [", joint.lower, ", ", joint.upper, "]"));
    }
    if (value >= joint.lower - kLimitTolerance && value <= joint.upper + kLimitTolerance) continue;
    const std::string what = str("joint '", joint.name, "' value ", value, " ", unit,
                                 " is outside its limits [", joint.lower, ", ", joint.upper, "]");
    if (mode == LimitMode::kStrict) {
      throw Error(what + " (strict mode; without it the value is clamped)");
    }
    const double clamped = std::clamp(value, joint.lower, joint.upper);
    warnings.push_back(str(what, "; clamped to ", clamped));
    (*q)[i] = clamped;
  }
  return warnings;
}

std::vector<JointAssignment> parse_joint_assignments(std::string_view text) {
  std::vector<JointAssignment> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = std::min(text.find(',', start), text.size());
    const std::string_view item = trim(text.substr(start, comma - start));
    start = comma + 1;
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      throw Error(str("joint assignment '", item, "' has no '='; expected NAME=VALUE, e.g. ",
                      "rh_FFJ3=0.5 (rad, or m for prismatic joints), items separated by commas"));
    }
    const std::string name(trim(item.substr(0, eq)));
    const std::string value_text(trim(item.substr(eq + 1)));
    if (name.empty()) {
      throw Error(str("joint assignment '", item, "' has no joint name before '='"));
    }
    char* end = nullptr;
    const double value = std::strtod(value_text.c_str(), &end);
    if (value_text.empty() || end != value_text.c_str() + value_text.size()) {
      throw Error(str("joint assignment '", item, "': value '", value_text,
                      "' is not a number; expected e.g. ", name, "=0.5"));
    }
    out.push_back({name, value});
  }
  return out;
}

Eigen::VectorXd joint_vector_from_assignments(const RobotModel& model,
                                              const std::vector<JointAssignment>& assignments) {
  Eigen::VectorXd q = neutral_configuration(model);
  for (const JointAssignment& a : assignments) q[model.dof_index(a.joint)] = a.value;
  return q;
}

}  // namespace transteleop
