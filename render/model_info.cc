#include "render/model_info.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"
#include "render/kinematics.h"
#include "render/rpy.h"

namespace transteleop {
namespace {

// Minimal JSON writing: strings escaped per RFC 8259, numbers with 10 significant digits
// (0.1 um on metre values), non-finite numbers as null.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == 0.0) return "0";  // also turns -0 into 0
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.10g", v);
  return buffer;
}

template <typename Vector>
std::string array(const Vector& v) {
  std::string out = "[";
  for (int i = 0; i < v.size(); ++i) out += (i ? ", " : "") + number(v[i]);
  return out + "]";
}

std::string string_array(const std::vector<std::string>& items, const std::string& indent) {
  if (items.empty()) return "[]";
  std::string out = "[\n";
  for (size_t i = 0; i < items.size(); ++i) {
    out += indent + "  " + quoted(items[i]) + (i + 1 < items.size() ? ",\n" : "\n");
  }
  return out + indent + "]";
}

}  // namespace

std::string model_info_json(const RobotModel& model, const Eigen::VectorXd& q,
                            const std::vector<std::string>& warnings) {
  TT_CHECK(q.size() == model.num_dofs(), "q has ", q.size(), " values, model has ",
           model.num_dofs());
  LinkPoses T_root_link;
  forward_kinematics(model, q, &T_root_link);

  std::ostringstream os;
  os << "{\n";
  os << "  \"robot\": " << quoted(model.name()) << ",\n";
  os << "  \"source\": " << quoted(model.source()) << ",\n";
  os << "  \"root_link\": " << quoted(model.link(0).name) << ",\n";
  os << "  \"num_dofs\": " << model.num_dofs() << ",\n";
  os << "  \"dofs\": " << string_array(model.dof_names(), "  ") << ",\n";

  os << "  \"joints\": [\n";
  for (int j = 0; j < model.num_joints(); ++j) {
    const RobotJoint& joint = model.joint(j);
    os << "    {\"name\": " << quoted(joint.name)
       << ", \"type\": " << quoted(std::string(joint_type_name(joint.type)))
       << ", \"parent\": " << quoted(model.link(joint.parent_link).name)
       << ", \"child\": " << quoted(model.link(joint.child_link).name)
       << ",\n     \"origin\": {\"xyz\": " << array(joint.T_parent_joint.translation())
       << ", \"rpy\": " << array(rpy_from_rotation(joint.T_parent_joint.linear())) << "}";
    if (joint.type != JointType::kFixed) {
      os << ",\n     \"axis\": " << array(joint.axis) << ", \"lower\": " << number(joint.lower)
         << ", \"upper\": " << number(joint.upper)
         << ", \"velocity\": " << number(joint.velocity_limit)
         << ", \"effort\": " << number(joint.effort_limit);
    }
    if (joint.is_mimic()) {
      // The composed relation to the coordinate, which is what FK uses.
      os << ",\n     \"mimic\": {\"joint\": " << quoted(joint.mimicked_joint)
         << ", \"coordinate\": " << quoted(model.dof_joint(joint.dof).name)
         << ", \"multiplier\": " << number(joint.multiplier)
         << ", \"offset\": " << number(joint.offset) << "}";
    }
    os << "}" << (j + 1 < model.num_joints() ? "," : "") << "\n";
  }
  os << "  ],\n";

  os << "  \"q\": {";
  for (int i = 0; i < model.num_dofs(); ++i) {
    os << (i ? ", " : "") << quoted(model.dof_joint(i).name) << ": " << number(q[i]);
  }
  os << "},\n";
  os << "  \"warnings\": " << string_array(warnings, "  ") << ",\n";

  os << "  \"links\": [\n";
  for (int l = 0; l < model.num_links(); ++l) {
    const RobotLink& link = model.link(l);
    const Eigen::Isometry3d& T = T_root_link[l];
    Eigen::Quaterniond quaternion(T.linear());
    if (quaternion.w() < 0.0) quaternion.coeffs() = -quaternion.coeffs();  // one of +-q: w >= 0
    os << "    {\"name\": " << quoted(link.name) << ", \"parent_joint\": "
       << (link.parent_joint < 0 ? std::string("null")
                                 : quoted(model.joint(link.parent_joint).name))
       << ", \"num_visuals\": " << link.visuals.size()
       << ",\n     \"position_m\": " << array(T.translation()) << ", \"quaternion_wxyz\": "
       << array(Eigen::Vector4d(quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()))
       << ", \"rpy_rad\": " << array(rpy_from_rotation(T.linear())) << "}"
       << (l + 1 < model.num_links() ? "," : "") << "\n";
  }
  os << "  ]\n}\n";
  return os.str();
}

}  // namespace transteleop
