#include "render/urdf_loader.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "core/text_match.h"
#include "render/mesh_loader.h"
#include "render/package_resolver.h"
#include "render/primitive_meshes.h"

namespace transteleop {
namespace {

std::string join(const std::vector<std::string>& parts, const std::string& separator) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? separator : "") + parts[i];
  return out;
}

// urdfdom reports problems only through console_bridge, whose output handler is process-wide.
// While urdfdom parses, its messages are routed here so they end up in our Error, not on stderr.
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*file*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

urdf::ModelInterfaceSharedPtr parse_urdf_capturing(const std::string& xml,
                                                   std::vector<std::string>* messages) {
  // The lock serialises callers around the process-wide handler; it protects library state that
  // is global by console_bridge's design, not state of ours.
  static std::mutex handler_mutex;
  std::lock_guard<std::mutex> lock(handler_mutex);
  CapturingOutputHandler handler;
  console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {  // urdfdom throws for e.g. a malformed version attribute
    handler.messages.push_back(e.what());
  }
  console_bridge::useOutputHandler(previous);
  *messages = std::move(handler.messages);
  return model;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  T.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return T;
}

// Each mesh file is read once per model; links sharing a file (f_distal on four fingers) share
// one TriangleMesh per distinct scale.
class MeshCache {
 public:
  std::shared_ptr<const TriangleMesh> get(const std::string& path, const Eigen::Vector3d& scale) {
    const auto key = std::make_tuple(path, scale.x(), scale.y(), scale.z());
    if (auto it = scaled_.find(key); it != scaled_.end()) return it->second;
    std::shared_ptr<const TriangleMesh>& raw = raw_[path];
    if (raw == nullptr) raw = std::make_shared<const TriangleMesh>(load_mesh_file(path));
    std::shared_ptr<const TriangleMesh> mesh =
        (scale.array() == 1.0).all()
            ? raw
            : std::make_shared<const TriangleMesh>(scale_mesh(*raw, scale));
    scaled_.emplace(key, mesh);
    return mesh;
  }

 private:
  std::map<std::string, std::shared_ptr<const TriangleMesh>> raw_;
  std::map<std::tuple<std::string, double, double, double>, std::shared_ptr<const TriangleMesh>>
      scaled_;
};

// Everything building one model needs; one per load call.
struct Builder {
  const urdf::ModelInterface& urdf;
  std::string urdf_dir;
  std::string source;
  const RobotLoadOptions& options;
  std::vector<std::string> search_path;
  std::map<std::string, int> document_index;  // joint name -> position in the URDF text
  MeshCache meshes;
  RobotModel::Parts parts;

  int joint_rank(const std::string& name) const {
    const auto it = document_index.find(name);
    return it == document_index.end() ? std::numeric_limits<int>::max() : it->second;
  }

  std::string where(const std::string& what) const { return str("URDF '", source, "': ", what); }

  std::vector<LinkVisual> visuals_of(const urdf::Link& link) {
    std::vector<urdf::VisualSharedPtr> visuals = link.visual_array;
    if (visuals.empty() && link.visual) visuals.push_back(link.visual);
    std::vector<LinkVisual> out;
    for (const urdf::VisualSharedPtr& visual : visuals) {
      if (!visual || !visual->geometry) continue;
      LinkVisual v;
      v.T_link_visual = to_isometry(visual->origin);
      const urdf::Geometry& g = *visual->geometry;
      const int segments = options.primitive_segments;
      switch (g.type) {
        case urdf::Geometry::BOX: {
          const auto& box = static_cast<const urdf::Box&>(g);
          const Eigen::Vector3d size(box.dim.x, box.dim.y, box.dim.z);
          v.mesh = std::make_shared<const TriangleMesh>(
              primitive(link, [&] { return make_box_mesh(size); }));
          v.source = str("box ", size.x(), " ", size.y(), " ", size.z());
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(g);
          v.mesh = std::make_shared<const TriangleMesh>(
              primitive(link, [&] { return make_cylinder_mesh(c.radius, c.length, segments); }));
          v.source = str("cylinder radius ", c.radius, " length ", c.length);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(g);
          v.mesh = std::make_shared<const TriangleMesh>(primitive(link, [&] {
            return make_sphere_mesh(s.radius, segments, std::max(2, segments / 2));
          }));
          v.source = str("sphere radius ", s.radius);
          break;
        }
        case urdf::Geometry::MESH: {
          if (!options.load_meshes) continue;
          const auto& m = static_cast<const urdf::Mesh&>(g);
          const ResolvedPath resolved = resolve_resource_path(m.filename, urdf_dir, search_path);
          if (resolved.path.empty()) {
            const bool is_package = m.filename.rfind("package://", 0) == 0;
            throw Error(where(str(
                "link '", link.name, "': mesh '", m.filename, "' not found; tried: ",
                resolved.tried.empty() ? std::string("(no package search directories)")
                                       : join(resolved.tried, ", "),
                is_package ? "; hint: pass --package-path DIR (a directory holding the package, "
                             "or the package itself) or set ROS_PACKAGE_PATH"
                           : "; hint: relative paths start at the URDF file's directory")));
          }
          const Eigen::Vector3d scale(m.scale.x, m.scale.y, m.scale.z);
          try {
            v.mesh = meshes.get(resolved.path, scale);
          } catch (const Error& e) {
            throw Error(where(str("link '", link.name, "': ", e.what())));
          }
          v.source = resolved.path;
          break;
        }
      }
      out.push_back(std::move(v));
    }
    return out;
  }

  template <typename Make>
  TriangleMesh primitive(const urdf::Link& link, Make make) const {
    try {
      return make();
    } catch (const Error& e) {
      throw Error(where(str("link '", link.name, "': ", e.what())));
    }
  }

  RobotJoint joint_of(const urdf::Joint& j, int parent_link, int child_link) const {
    RobotJoint out;
    out.name = j.name;
    out.parent_link = parent_link;
    out.child_link = child_link;
    out.T_parent_joint = to_isometry(j.parent_to_joint_origin_transform);
    switch (j.type) {
      case urdf::Joint::REVOLUTE:
        out.type = JointType::kRevolute;
        break;
      case urdf::Joint::CONTINUOUS:
        out.type = JointType::kContinuous;
        break;
      case urdf::Joint::PRISMATIC:
        out.type = JointType::kPrismatic;
        break;
      case urdf::Joint::FIXED:
        out.type = JointType::kFixed;
        break;
      default:
        throw Error(where(str("joint '", j.name, "' has type ",
                              j.type == urdf::Joint::FLOATING ? "floating"
                              : j.type == urdf::Joint::PLANAR ? "planar"
                                                              : "unknown",
                              "; supported: revolute, continuous, prismatic, fixed")));
    }
    if (out.type == JointType::kFixed) return out;
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!(axis.norm() > 1e-12) || !axis.allFinite()) {
      throw Error(where(str("joint '", j.name, "' has axis (", axis.transpose(),
                            "); expected a non-zero direction")));
    }
    out.axis = axis.normalized();
    if (j.limits) {
      out.velocity_limit = j.limits->velocity;
      out.effort_limit = j.limits->effort;
    }
    if (out.type == JointType::kContinuous) {
      out.lower = -std::numeric_limits<double>::infinity();
      out.upper = std::numeric_limits<double>::infinity();
    } else {
      // urdfdom already rejects revolute and prismatic joints without <limit>.
      TT_CHECK(j.limits != nullptr, "joint ", j.name);
      out.lower = j.limits->lower;
      out.upper = j.limits->upper;
      if (!(out.lower <= out.upper)) {
        throw Error(where(str("joint '", j.name, "' has limits lower ", out.lower, " > upper ",
                              out.upper, "; expected lower <= upper")));
      }
    }
    if (j.mimic) {
      out.mimicked_joint = j.mimic->joint_name;
      out.multiplier = j.mimic->multiplier;
      out.offset = j.mimic->offset;
      if (out.mimicked_joint.empty()) {
        throw Error(where(str("joint '", j.name, "' has a <mimic> without a joint name")));
      }
    }
    return out;
  }

  // Pre-order depth first from the root, children in URDF order: every joint lands after the
  // joint above its parent link (the topological order RobotModel requires).
  void visit(const urdf::Link& link, int parent_joint) {
    const int index = static_cast<int>(parts.links.size());
    RobotLink out;
    out.name = link.name;
    out.parent_joint = parent_joint;
    out.visuals = visuals_of(link);
    parts.links.push_back(std::move(out));
    std::vector<urdf::JointSharedPtr> children = link.child_joints;
    std::sort(children.begin(), children.end(), [&](const auto& a, const auto& b) {
      return std::make_pair(joint_rank(a->name), a->name) <
             std::make_pair(joint_rank(b->name), b->name);
    });
    for (const urdf::JointSharedPtr& j : children) {
      const urdf::LinkConstSharedPtr child = urdf.getLink(j->child_link_name);
      TT_CHECK(child != nullptr, "urdfdom tree without child link ", j->child_link_name);
      const int joint_index = static_cast<int>(parts.joints.size());
      parts.joints.push_back(joint_of(*j, index, static_cast<int>(parts.links.size())));
      visit(*child, joint_index);
    }
  }

  // Actuated joints get coordinates in URDF order; each mimic joint then points at the coordinate
  // of the actuated joint its chain ends in:  v_m = a1 v_s1 + b1,  v_s1 = a2 v_s2 + b2, ...
  // gives v_m = (a1 a2) v_s2 + (a1 b2 + b1), composed until s_k is actuated.
  void assign_dofs() {
    std::vector<int> actuated;
    for (int j = 0; j < static_cast<int>(parts.joints.size()); ++j) {
      const RobotJoint& jt = parts.joints[j];
      if (jt.type != JointType::kFixed && !jt.is_mimic()) actuated.push_back(j);
    }
    std::stable_sort(actuated.begin(), actuated.end(), [&](int a, int b) {
      return joint_rank(parts.joints[a].name) < joint_rank(parts.joints[b].name);
    });
    for (int i = 0; i < static_cast<int>(actuated.size()); ++i) parts.joints[actuated[i]].dof = i;
    parts.dof_joints = actuated;

    std::map<std::string, int> by_name;
    std::vector<std::string> names;
    for (int j = 0; j < static_cast<int>(parts.joints.size()); ++j) {
      by_name[parts.joints[j].name] = j;
      names.push_back(parts.joints[j].name);
    }
    // The URDF's own (multiplier, offset) per joint, before composing overwrites them.
    std::vector<std::pair<double, double>> raw;
    for (const RobotJoint& jt : parts.joints) raw.emplace_back(jt.multiplier, jt.offset);
    for (RobotJoint& m : parts.joints) {
      if (!m.is_mimic()) continue;
      double multiplier = m.multiplier;
      double offset = m.offset;
      std::string chain = m.name;
      int source_joint = -1;
      std::string next = m.mimicked_joint;
      for (size_t steps = 0;; ++steps) {
        const auto it = by_name.find(next);
        if (it == by_name.end()) {
          throw Error(
              where(str("joint '", m.name, "' mimics '", next,
                        "', which is not a joint of this robot", did_you_mean(next, names))));
        }
        const RobotJoint& s = parts.joints[it->second];
        chain += " -> " + s.name;
        if (s.type == JointType::kFixed) {
          throw Error(where(str("joint '", m.name, "' mimics the fixed joint '", s.name, "' (",
                                chain, "); expected a moving joint")));
        }
        if (!s.is_mimic()) {
          source_joint = it->second;
          break;
        }
        if (steps > parts.joints.size()) {
          throw Error(where(str("mimic joints form a cycle: ", chain)));
        }
        offset += multiplier * raw[it->second].second;
        multiplier *= raw[it->second].first;
        next = s.mimicked_joint;
      }
      m.dof = parts.joints[source_joint].dof;
      m.multiplier = multiplier;
      m.offset = offset;
    }
  }
};

}  // namespace

std::vector<std::string> urdf_joint_order(const std::string& xml) {
  // A minimal XML walk, enough for text urdfdom has already accepted: skip comments, CDATA,
  // processing instructions and declarations, track element depth (quotes respected inside
  // tags), record the name attribute of <joint> elements at depth 1 (children of <robot>), so a
  // <joint> inside <transmission> or <gazebo> is not counted.
  std::vector<std::string> names;
  int depth = 0;
  size_t i = 0;
  auto skip_past = [&](const char* terminator) {
    const size_t end = xml.find(terminator, i);
    i = end == std::string::npos ? xml.size() : end + std::char_traits<char>::length(terminator);
  };
  while ((i = xml.find('<', i)) != std::string::npos) {
    if (xml.compare(i, 4, "<!--") == 0) {
      skip_past("-->");
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      skip_past("]]>");
    } else if (xml.compare(i, 2, "<?") == 0) {
      skip_past("?>");
    } else if (xml.compare(i, 2, "<!") == 0) {
      skip_past(">");
    } else if (xml.compare(i, 2, "</") == 0) {
      --depth;
      skip_past(">");
    } else {
      // Start tag: find its end outside quotes.
      size_t end = i + 1;
      char quote = 0;
      for (; end < xml.size(); ++end) {
        const char c = xml[end];
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          break;
        }
      }
      const std::string tag = xml.substr(i + 1, end - i - 1);
      const bool self_closing = !tag.empty() && tag.back() == '/';
      const size_t name_end = tag.find_first_of(" \t\r\n/");
      const std::string element = tag.substr(0, name_end);
      if (depth == 1 && element == "joint") {
        // name="..." or name='...' as a whole attribute name (not e.g. "joint_name=").
        for (size_t p = tag.find("name"); p != std::string::npos; p = tag.find("name", p + 1)) {
          if (p == 0 || !std::isspace(static_cast<unsigned char>(tag[p - 1]))) continue;
          size_t q = tag.find_first_not_of(" \t\r\n", p + 4);
          if (q == std::string::npos || tag[q] != '=') continue;
          q = tag.find_first_not_of(" \t\r\n", q + 1);
          if (q == std::string::npos || (tag[q] != '"' && tag[q] != '\'')) continue;
          const size_t close = tag.find(tag[q], q + 1);
          if (close == std::string::npos) break;
          names.push_back(tag.substr(q + 1, close - q - 1));
          break;
        }
      }
      if (!self_closing) ++depth;
      i = end + 1;
    }
  }
  return names;
}

RobotModel load_urdf_string(const std::string& xml, const std::string& urdf_dir,
                            const std::string& source, const RobotLoadOptions& options) {
  std::vector<std::string> messages;
  const urdf::ModelInterfaceSharedPtr urdf = parse_urdf_capturing(xml, &messages);
  if (!urdf) {
    throw Error(str("URDF '", source, "' could not be parsed by urdfdom: ",
                    messages.empty() ? std::string("(no message)") : join(messages, "; "),
                    "; expected a valid URDF <robot> document"));
  }
  const char* ros_package_path =
      options.use_ros_package_path ? std::getenv("ROS_PACKAGE_PATH") : nullptr;
  Builder builder{
      *urdf,
      urdf_dir,
      source,
      options,
      package_search_path(options.package_path, ros_package_path ? ros_package_path : ""),
      {},
      {},
      {}};
  const std::vector<std::string> order = urdf_joint_order(xml);
  for (int k = 0; k < static_cast<int>(order.size()); ++k) builder.document_index[order[k]] = k;
  builder.parts.name = urdf->getName();
  builder.parts.source = source;
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  if (!root) throw Error(str("URDF '", source, "' has no root link"));
  builder.visit(*root, -1);
  builder.assign_dofs();
  return RobotModel(std::move(builder.parts));
}

RobotModel load_urdf_file(const std::string& path, const RobotLoadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error(str("URDF file '", path,
                    "' cannot be opened (missing or unreadable); expected a "
                    "URDF file path or builtin:<name>"));
  }
  std::stringstream text;
  text << in.rdbuf();
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return load_urdf_string(text.str(), dir, path, options);
}

}  // namespace transteleop
