#include "dataset/hand_mapping.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/text_match.h"

namespace transteleop {
namespace {

std::vector<std::string> bighand_names() {
  std::vector<std::string> names;
  for (int i = 0; i < kNumBigHandKeypoints; ++i)
    names.push_back(bighand_keypoint_name(static_cast<BigHandKeypoint>(i)));
  return names;
}

// The keys of a map section, in document order (ConfigReader names the keys it reads; a map
// whose keys are names chosen by the user, like `fingers`, has to be listed first).
std::vector<std::string> map_keys(ConfigReader* parent, const std::string& key) {
  const YAML::Node node = parent->get<YAML::Node>(key, YAML::Node());
  std::vector<std::string> keys;
  if (!node.IsDefined() || node.IsNull()) return keys;
  if (!node.IsMap()) {
    throw Error(str(parent->where(), ", line ", node.Mark().line + 1, ": key '", key,
                    "' expects a map of names, found '", YAML::Dump(node), "'"));
  }
  for (const auto& entry : node) keys.push_back(entry.first.as<std::string>());
  return keys;
}

// Runs a model lookup and re-throws its Error with the config location in front.
template <typename Lookup>
int lookup(const ConfigReader& reader, const std::string& key, Lookup&& f) {
  try {
    return f();
  } catch (const Error& e) {
    throw Error(str(reader.where(), ": key '", key, "': ", e.what()));
  }
}

Eigen::Vector3d read_vector3(ConfigReader* reader, const std::string& key,
                             const Eigen::Vector3d& fallback) {
  if (!reader->has(key)) {
    reader->get<YAML::Node>(key, YAML::Node());  // marks the key known
    return fallback;
  }
  const std::vector<double> v = reader->get<std::vector<double>>(key, {});
  if (v.size() != 3) {
    throw Error(str(reader->where(), ": key '", key, "' expects 3 numbers [x, y, z], found ",
                    v.size()));
  }
  Eigen::Vector3d out(v[0], v[1], v[2]);
  if (!out.allFinite()) throw Error(str(reader->where(), ": key '", key, "' is not finite"));
  return out;
}

double read_weight(ConfigReader* reader, const std::string& key, double fallback) {
  const double w = reader->get<double>(key, fallback);
  if (!(w >= 0.0) || !std::isfinite(w)) {
    throw Error(str(reader->where(), ": key '", key, "' is a weight and must be >= 0, found ", w));
  }
  return w;
}

// `keypoints`: name -> link or {link, point}.
std::vector<RobotPoint> read_keypoints(ConfigReader* root, const RobotModel& model) {
  std::vector<RobotPoint> points(kNumBigHandKeypoints);
  const std::vector<std::string> names = map_keys(root, "keypoints");
  ConfigReader section = root->section("keypoints");
  if (names.empty()) {
    throw Error(str(root->where(), ": missing required section 'keypoints' (BigHand keypoint "
                    "-> robot link)"));
  }
  for (const std::string& name : names) {
    const BigHandKeypoint kp = bighand_keypoint_from_name(name, section.where());
    RobotPoint& point = points[static_cast<int>(kp)];
    const YAML::Node value = section.get<YAML::Node>(name, YAML::Node());
    if (value.IsScalar()) {
      const std::string link = value.as<std::string>();
      point.link = lookup(section, name, [&] { return model.link_index(link); });
    } else {
      ConfigReader entry = section.section(name);
      const std::string link = entry.require<std::string>("link");
      point.link = lookup(entry, "link", [&] { return model.link_index(link); });
      point.point_link = read_vector3(&entry, "point", Eigen::Vector3d::Zero());
      entry.finish();
    }
  }
  section.finish();
  return points;
}

// A keypoint name that must be mapped in `keypoints`.
BigHandKeypoint mapped_keypoint(const std::string& name, const std::string& where,
                                const std::vector<RobotPoint>& keypoints) {
  const BigHandKeypoint kp = bighand_keypoint_from_name(name, where);
  if (keypoints[static_cast<int>(kp)].link < 0) {
    throw Error(str(where, ": keypoint '", name,
                    "' has no robot point; add it to the 'keypoints' section"));
  }
  return kp;
}

PalmFrameMapping read_palm_frame(ConfigReader reader, const std::vector<RobotPoint>& keypoints) {
  PalmFrameMapping frame;
  const std::string where = reader.where();
  frame.wrist = mapped_keypoint(reader.get<std::string>("wrist", "Wrist"), where, keypoints);
  const auto forward = reader.get<std::vector<std::string>>("forward", {"MMCP", "RMCP"});
  if (forward.empty()) throw Error(str(where, ": key 'forward' needs at least one keypoint"));
  for (const std::string& name : forward)
    frame.forward.push_back(mapped_keypoint(name, where, keypoints));
  const auto radial = reader.get<std::vector<std::string>>("radial", {"RMCP", "IMCP"});
  if (radial.size() != 2) {
    throw Error(str(where, ": key 'radial' expects two keypoints [from, to], found ",
                    radial.size()));
  }
  frame.radial_from = mapped_keypoint(radial[0], where, keypoints);
  frame.radial_to = mapped_keypoint(radial[1], where, keypoints);
  reader.finish();
  return frame;
}

FingerMapping read_finger(const std::string& name, ConfigReader reader, const RobotModel& model,
                          const std::vector<RobotPoint>& keypoints) {
  FingerMapping finger;
  finger.name = name;
  const std::string where = reader.where();
  const auto chain = reader.require<std::vector<std::string>>("chain");
  if (chain.size() < 2) {
    throw Error(str(where, ": key 'chain' needs at least 2 keypoints (base to tip), found ",
                    chain.size()));
  }
  for (const std::string& kp_name : chain) {
    const BigHandKeypoint kp = mapped_keypoint(kp_name, where, keypoints);
    if (std::find(finger.chain.begin(), finger.chain.end(), kp) != finger.chain.end())
      throw Error(str(where, ": keypoint '", kp_name, "' appears twice in 'chain'"));
    finger.chain.push_back(kp);
    finger.robot_chain.push_back(keypoints[static_cast<int>(kp)]);
  }
  const std::string anchor = reader.get<std::string>("anchor", "moving");
  if (anchor == "moving") {
    finger.anchor = ChainAnchor::kMoving;
  } else if (anchor == "fixed") {
    finger.anchor = ChainAnchor::kFixed;
  } else {
    throw Error(str(where, ": key 'anchor' expects 'moving' or 'fixed', found '", anchor, "'",
                    did_you_mean(anchor, {"moving", "fixed"})));
  }

  // position_goals: {keypoint: weight}; default: the tip with weight 1.
  const std::vector<std::string> goal_names = map_keys(&reader, "position_goals");
  ConfigReader goals = reader.section("position_goals");
  for (const std::string& kp_name : goal_names) {
    const BigHandKeypoint kp = bighand_keypoint_from_name(kp_name, goals.where());
    const auto it = std::find(finger.chain.begin(), finger.chain.end(), kp);
    if (it == finger.chain.end()) {
      throw Error(str(goals.where(), ": keypoint '", kp_name, "' is not in this finger's chain ",
                      "(a position goal is on a chain point)"));
    }
    const int index = static_cast<int>(it - finger.chain.begin());
    if (index == 0) {
      throw Error(str(goals.where(), ": keypoint '", kp_name, "' is the chain's base, which ",
                      "anchors the rescaled goals and cannot be a goal itself"));
    }
    finger.position_goals.push_back({index, read_weight(&goals, kp_name, 1.0)});
  }
  goals.finish();
  if (goal_names.empty()) finger.position_goals.push_back({finger.tip_index(), 1.0});

  // direction_goals: {link: {axis, from, to, weight}}.
  const std::vector<std::string> links = map_keys(&reader, "direction_goals");
  ConfigReader directions = reader.section("direction_goals");
  for (const std::string& link_name : links) {
    ConfigReader entry = directions.section(link_name);
    DirectionGoalSpec spec;
    spec.link = lookup(directions, link_name, [&] { return model.link_index(link_name); });
    const Eigen::Vector3d axis = read_vector3(&entry, "axis", Eigen::Vector3d::UnitZ());
    if (axis.norm() < 1e-9) throw Error(str(entry.where(), ": key 'axis' is the zero vector"));
    spec.axis_link = axis.normalized();
    spec.human_from = bighand_keypoint_from_name(entry.require<std::string>("from"), entry.where());
    spec.human_to = bighand_keypoint_from_name(entry.require<std::string>("to"), entry.where());
    if (spec.human_from == spec.human_to)
      throw Error(str(entry.where(), ": 'from' and 'to' are the same keypoint"));
    spec.weight = read_weight(&entry, "weight", 0.1);
    entry.finish();
    finger.direction_goals.push_back(spec);
  }
  directions.finish();
  reader.finish();
  return finger;
}

CollisionSettings read_collision(ConfigReader reader, const RobotModel& model) {
  CollisionSettings c;
  const std::string mode = reader.get<std::string>("mode", "when_colliding");
  if (mode == "off") {
    c.mode = CollisionMode::kOff;
  } else if (mode == "when_colliding") {
    c.mode = CollisionMode::kWhenColliding;
  } else if (mode == "always") {
    c.mode = CollisionMode::kAlways;
  } else {
    throw Error(str(reader.where(), ": key 'mode' expects off, when_colliding or always, found '",
                    mode, "'", did_you_mean(mode, {"off", "when_colliding", "always"})));
  }
  c.weight = read_weight(&reader, "weight", c.weight);
  c.margin_m = reader.get<double>("margin_m", c.margin_m);
  if (!std::isfinite(c.margin_m))
    throw Error(str(reader.where(), ": key 'margin_m' is not finite"));
  const std::vector<std::string> names = map_keys(&reader, "capsules");
  ConfigReader capsules = reader.section("capsules");
  for (const std::string& name : names) {
    ConfigReader entry = capsules.section(name);
    CollisionCapsule capsule;
    capsule.name = name;
    const std::string link = entry.require<std::string>("link");
    capsule.link = lookup(entry, "link", [&] { return model.link_index(link); });
    capsule.a_link = read_vector3(&entry, "from", Eigen::Vector3d::Zero());
    capsule.b_link = read_vector3(&entry, "to", Eigen::Vector3d::Zero());
    capsule.radius_m = entry.require<double>("radius_m");
    if (!(capsule.radius_m >= 0.0) || !std::isfinite(capsule.radius_m)) {
      throw Error(str(entry.where(), ": key 'radius_m' must be >= 0, found ", capsule.radius_m));
    }
    const std::string group = entry.require<std::string>("group");
    auto it = std::find(c.groups.begin(), c.groups.end(), group);
    if (it == c.groups.end()) it = c.groups.insert(c.groups.end(), group);
    capsule.group = static_cast<int>(it - c.groups.begin());
    entry.finish();
    c.capsules.push_back(capsule);
  }
  capsules.finish();
  reader.finish();
  for (int i = 0; i < static_cast<int>(c.capsules.size()); ++i)
    for (int j = i + 1; j < static_cast<int>(c.capsules.size()); ++j)
      if (c.capsules[i].group != c.capsules[j].group) c.pairs.emplace_back(i, j);
  for (int p = 0; p < static_cast<int>(c.pairs.size()); ++p) {
    int ga = c.capsules[c.pairs[p].first].group, gb = c.capsules[c.pairs[p].second].group;
    if (ga > gb) std::swap(ga, gb);
    auto it = std::find_if(c.group_pairs.begin(), c.group_pairs.end(),
                           [&](const auto& g) { return g.group_a == ga && g.group_b == gb; });
    if (it == c.group_pairs.end()) it = c.group_pairs.insert(c.group_pairs.end(), {ga, gb, {}});
    it->pairs.push_back(p);
  }
  return c;
}

}  // namespace

BigHandKeypoint bighand_keypoint_from_name(const std::string& name, const std::string& where) {
  for (int i = 0; i < kNumBigHandKeypoints; ++i) {
    if (name == bighand_keypoint_name(static_cast<BigHandKeypoint>(i)))
      return static_cast<BigHandKeypoint>(i);
  }
  throw Error(str(where, ": unknown BigHand keypoint '", name, "'",
                  did_you_mean(name, bighand_names()),
                  "; valid: Wrist, TMCP, IMCP, MMCP, RMCP, PMCP, TPIP, TDIP, TTIP, IPIP, IDIP, "
                  "ITIP, MPIP, MDIP, MTIP, RPIP, RDIP, RTIP, PPIP, PDIP, PTIP"));
}

HandMapping read_hand_mapping(ConfigReader root, const RobotModel& model) {
  HandMapping m;
  m.source = root.origin();
  m.robot = root.get<std::string>("robot", "");
  const std::string side = root.get<std::string>("human_hand", "right");
  if (side == "right") {
    m.human_side = HandSide::kRight;
  } else if (side == "left") {
    m.human_side = HandSide::kLeft;
  } else {
    throw Error(str(root.where(), ": key 'human_hand' expects right or left, found '", side, "'"));
  }
  const std::string palm = root.require<std::string>("palm_link");
  m.palm_link = lookup(root, "palm_link", [&] { return model.link_index(palm); });

  m.keypoints = read_keypoints(&root, model);
  m.palm_frame = read_palm_frame(root.section("palm_frame"), m.keypoints);

  const std::vector<std::string> finger_names = map_keys(&root, "fingers");
  ConfigReader fingers = root.section("fingers");
  if (finger_names.empty())
    throw Error(str(root.where(), ": missing required section 'fingers'"));
  std::set<BigHandKeypoint> used;
  for (const std::string& name : finger_names) {
    m.fingers.push_back(read_finger(name, fingers.section(name), model, m.keypoints));
    for (BigHandKeypoint kp : m.fingers.back().chain) {
      if (!used.insert(kp).second) {
        throw Error(str(fingers.where(), ": keypoint '", bighand_keypoint_name(kp),
                        "' is in the chains of two fingers (the second: '", name, "')"));
      }
    }
  }
  fingers.finish();

  // Limits: the model's, then the overrides.
  m.lower_limits = model.lower_limits();
  m.upper_limits = model.upper_limits();
  const std::vector<std::string> limit_names = map_keys(&root, "joint_limits");
  ConfigReader limits = root.section("joint_limits");
  for (const std::string& joint : limit_names) {
    const int dof = lookup(limits, joint, [&] { return model.dof_index(joint); });
    const auto range = limits.get<std::vector<double>>(joint, {});
    if (range.size() != 2 || !(range[0] <= range[1])) {
      throw Error(str(limits.where(), ": key '", joint, "' expects [lower, upper] with lower <= ",
                      "upper (rad or m)"));
    }
    const double lo = model.lower_limits()[dof], hi = model.upper_limits()[dof];
    // Overrides may only narrow the model's limits; published limits are rounded (the release's
    // 1.571 for pi/2), so up to 1 mrad beyond is taken as the model's limit.
    constexpr double kRoundingTolerance = 1e-3;
    if (range[0] < lo - kRoundingTolerance || range[1] > hi + kRoundingTolerance) {
      throw Error(str(limits.where(), ": key '", joint, "': [", range[0], ", ", range[1],
                      "] is outside the model's limits [", lo, ", ", hi,
                      "] (overrides may only narrow them)"));
    }
    m.lower_limits[dof] = std::max(range[0], lo);
    m.upper_limits[dof] = std::min(range[1], hi);
  }
  limits.finish();

  const std::vector<std::string> fixed_names = map_keys(&root, "fixed_joints");
  ConfigReader fixed = root.section("fixed_joints");
  for (const std::string& joint : fixed_names) {
    FixedJoint f;
    f.dof = lookup(fixed, joint, [&] { return model.dof_index(joint); });
    f.value = fixed.get<double>(joint, 0.0);
    if (f.value < m.lower_limits[f.dof] - 1e-9 || f.value > m.upper_limits[f.dof] + 1e-9) {
      throw Error(str(fixed.where(), ": key '", joint, "' = ", f.value, " is outside its limits [",
                      m.lower_limits[f.dof], ", ", m.upper_limits[f.dof], "]"));
    }
    m.fixed_joints.push_back(f);
  }
  fixed.finish();

  // couplings: {joint: the joint it may not exceed}.
  const std::vector<std::string> coupled = map_keys(&root, "couplings");
  ConfigReader couplings = root.section("couplings");
  std::set<int> in_coupling;
  for (const std::string& joint : coupled) {
    JointCoupling c;
    c.lower_dof = lookup(couplings, joint, [&] { return model.dof_index(joint); });
    const std::string upper = couplings.get<std::string>(joint, "");
    c.upper_dof = lookup(couplings, joint, [&] { return model.dof_index(upper); });
    if (c.upper_dof == c.lower_dof)
      throw Error(str(couplings.where(), ": key '", joint, "' is coupled to itself"));
    for (int dof : {c.lower_dof, c.upper_dof}) {
      if (!in_coupling.insert(dof).second) {
        throw Error(str(couplings.where(), ": joint '", model.dof_joint(dof).name,
                        "' is in two couplings (each joint may be in one)"));
      }
    }
    m.couplings.push_back(c);
  }
  couplings.finish();

  m.collision = read_collision(root.section("collision"), model);

  m.output_joint_names = root.require<std::vector<std::string>>("output_joints");
  std::set<int> seen;
  for (const std::string& joint : m.output_joint_names) {
    const int dof = lookup(root, "output_joints", [&] { return model.dof_index(joint); });
    if (!seen.insert(dof).second)
      throw Error(str(root.where(), ": key 'output_joints' lists '", joint, "' twice"));
    m.output_dofs.push_back(dof);
  }
  root.finish();

  // Fixed joints are neither coupled nor free; a fixed joint in a coupling is a mapping error.
  for (const JointCoupling& c : m.couplings) {
    for (const FixedJoint& f : m.fixed_joints) {
      if (f.dof == c.lower_dof || f.dof == c.upper_dof) {
        throw Error(str(m.source, ": joint '", model.dof_joint(f.dof).name,
                        "' is both fixed and coupled"));
      }
    }
  }
  return m;
}

HandMapping parse_hand_mapping(const std::string& yaml_text, const std::string& origin,
                               const RobotModel& model) {
  return read_hand_mapping(ConfigReader::parse(yaml_text, origin), model);
}

HandMapping load_hand_mapping(const std::string& path, const RobotModel& model) {
  return read_hand_mapping(ConfigReader::load(path), model);
}

std::string shadow_mapping_path(const std::string& source_dir) {
  return source_dir + "/configs/robots/shadow_e_right.yaml";
}

}  // namespace transteleop
