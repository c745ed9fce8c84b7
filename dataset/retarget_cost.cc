#include "dataset/retarget_cost.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace transteleop {

void check_palm_is_fixed(const RobotModel& model, const HandMapping& mapping) {
  std::vector<bool> fixed(model.num_dofs(), false);
  for (const FixedJoint& f : mapping.fixed_joints) fixed[f.dof] = true;
  for (int link = mapping.palm_link; model.link(link).parent_joint >= 0;) {
    const RobotJoint& joint = model.joint(model.link(link).parent_joint);
    if (joint.dof >= 0 && !fixed[joint.dof]) {
      throw Error(str(mapping.source, ": joint '", joint.name, "' moves the palm link '",
                      model.link(mapping.palm_link).name, "'; list it (or the joint it mimics) ",
                      "under fixed_joints (the goals are expressed in the palm frame)"));
    }
    link = joint.parent_link;
  }
}

double segment_closest_points(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                              const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, double* s,
                              double* t) {
  // Minimize |a0 + s d1 - b0 - t d2|^2 over the unit square: s from the unconstrained minimum
  // (t eliminated), clamped; t for that s, clamped; s again for a clamped t.
  constexpr double kEps = 1e-18;
  const Eigen::Vector3d d1 = a1 - a0, d2 = b1 - b0, r = a0 - b0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double sc = 0.0, tc = 0.0;
  if (a <= kEps && e <= kEps) {
    sc = tc = 0.0;
  } else if (a <= kEps) {
    tc = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      sc = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;  // >= 0; ~0 for parallel segments (any s: take 0)
      sc = denom > 1e-12 * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      tc = (b * sc + f) / e;
      if (tc < 0.0) {
        tc = 0.0;
        sc = std::clamp(-c / a, 0.0, 1.0);
      } else if (tc > 1.0) {
        tc = 1.0;
        sc = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  *s = sc;
  *t = tc;
  return ((a0 + sc * d1) - (b0 + tc * d2)).norm();
}

void capsule_gaps(const RobotModel& model, const HandMapping& mapping, const LinkPoses& T_root_link,
                  std::vector<double>* gaps_m) {
  TT_CHECK(static_cast<int>(T_root_link.size()) == model.num_links(), "link poses for ",
           T_root_link.size(), " links, model has ", model.num_links());
  const auto& capsules = mapping.collision.capsules;
  gaps_m->resize(mapping.collision.pairs.size());
  for (size_t i = 0; i < mapping.collision.pairs.size(); ++i) {
    const CollisionCapsule& A = capsules[mapping.collision.pairs[i].first];
    const CollisionCapsule& B = capsules[mapping.collision.pairs[i].second];
    double s, t;
    const double d = segment_closest_points(
        T_root_link[A.link] * A.a_link, T_root_link[A.link] * A.b_link,
        T_root_link[B.link] * B.a_link, T_root_link[B.link] * B.b_link, &s, &t);
    (*gaps_m)[i] = d - A.radius_m - B.radius_m;
  }
}

// ---------------------------------------------------------------------------------------------

namespace {

// Whether a free coordinate moves `link` relative to the (fixed) palm: a joint with a free dof
// on the path from the link up to the root.
bool moves_with_free_joints(const RobotModel& model, const RetargetParameters& parameters,
                            int link) {
  while (model.link(link).parent_joint >= 0) {
    const RobotJoint& joint = model.joint(model.link(link).parent_joint);
    if (joint.dof >= 0 && parameters.slot_of_dof(joint.dof) >= 0) return true;
    link = joint.parent_link;
  }
  return false;
}

}  // namespace

RetargetGoalCost::RetargetGoalCost(const RobotModel& model, const HandMapping& mapping,
                                   const RetargetReference& reference,
                                   const RetargetParameters& parameters, RetargetGoalTerms terms)
    : model_(model), mapping_(mapping), reference_(reference), parameters_(parameters) {
  check_palm_is_fixed(model, mapping);
  for (int f = 0; f < static_cast<int>(mapping.fingers.size()); ++f) {
    const FingerMapping& finger = mapping.fingers[f];
    // A base point that no free joint moves (every Shadow finger but the little one) stays at its
    // neutral palm position: the moving anchor is then the fixed one, without its Jacobian.
    const bool moving = finger.anchor == ChainAnchor::kMoving &&
                        moves_with_free_joints(model, parameters, finger.robot_chain[0].link);
    if (terms.positions) {
      for (const PositionGoalSpec& g : finger.position_goals) {
        const RobotPoint& point = finger.robot_chain[g.chain_index];
        std::vector<int> slots = parameters.slots_moving(model, point.link);
        if (moving) {
          const std::vector<int> base = parameters.slots_moving(model, finger.robot_chain[0].link);
          slots.insert(slots.end(), base.begin(), base.end());
          std::sort(slots.begin(), slots.end());
          slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
        }
        positions_.push_back({f, g.chain_index, point, finger.robot_chain[0], moving, g.weight,
                              std::move(slots)});
      }
    }
    if (terms.directions) {
      for (int d = 0; d < static_cast<int>(finger.direction_goals.size()); ++d) {
        const DirectionGoalSpec& g = finger.direction_goals[d];
        directions_.push_back({f, d, g.link, g.axis_link, g.weight,
                               parameters.slots_moving(model, g.link)});
      }
    }
  }
  const int rows = 3 * static_cast<int>(positions_.size() + directions_.size());
  TT_CHECK(rows > 0, "goal cost without goals");
  set_num_residuals(rows);
  *mutable_parameter_block_sizes() = parameters.block_sizes();

  goals_.T_input_human = Eigen::Isometry3d::Identity();
  goals_.fingers.resize(mapping.fingers.size());
  for (size_t f = 0; f < mapping.fingers.size(); ++f) {
    goals_.fingers[f].offsets_palm_m.assign(mapping.fingers[f].chain.size(), Eigen::Vector3d::Zero());
    goals_.fingers[f].directions_palm.assign(mapping.fingers[f].direction_goals.size(),
                                             Eigen::Vector3d::UnitZ());
  }
  J_a_.resize(3, model.num_dofs());
  J_b_.resize(3, model.num_dofs());
}

void RetargetGoalCost::set_goals(const RetargetGoals& goals) {
  TT_CHECK(goals.fingers.size() == mapping_.fingers.size(), "goals for ", goals.fingers.size(),
           " fingers, mapping has ", mapping_.fingers.size());
  goals_ = goals;
}

std::vector<std::string> RetargetGoalCost::residual_names() const {
  std::vector<std::string> names;
  for (const PositionTerm& t : positions_) {
    const FingerMapping& finger = mapping_.fingers[t.finger];
    for (const char* axis : {" x", " y", " z"})
      names.push_back(str(finger.name, ".", bighand_keypoint_name(finger.chain[t.chain_index]),
                          " position", axis));
  }
  for (const DirectionTerm& t : directions_) {
    for (const char* axis : {" x", " y", " z"})
      names.push_back(str(mapping_.fingers[t.finger].name, ".", model_.link(t.link).name,
                          " direction", axis));
  }
  return names;
}

bool RetargetGoalCost::Evaluate(double const* const* parameters, double* residuals,
                                double** jacobians) const {
  x_.resize(parameters_.num_x());
  parameters_.gather(parameters, x_.data());
  parameters_.q_from_x(x_.data(), &q_);
  forward_kinematics(model_, q_, &T_root_link_);
  const Eigen::Isometry3d& T_root_palm = T_root_link_[mapping_.palm_link];
  const Eigen::Matrix3d R_palm_root = T_root_palm.linear().transpose();
  auto to_palm = [&](const RobotPoint& p) {
    return Eigen::Vector3d(R_palm_root *
                           (T_root_link_[p.link] * p.point_link - T_root_palm.translation()));
  };
  double** J = jacobians;  // per block, (rows, block size); null blocks are constant
  if (J) parameters_.zero_jacobians(num_residuals(), J);

  int row = 0;
  for (const PositionTerm& t : positions_) {
    const Eigen::Vector3d p = to_palm(t.point);
    const Eigen::Vector3d anchor =
        t.moving_anchor ? to_palm(t.base) : reference_.chain_points_palm_m[t.finger][0];
    Eigen::Map<Eigen::Vector3d>(residuals + row) =
        t.weight * (p - anchor - goals_.fingers[t.finger].offsets_palm_m[t.chain_index]);
    if (J) {
      point_jacobian(model_, T_root_link_, t.point.link, t.point.point_link, &J_a_);
      if (t.moving_anchor) {
        point_jacobian(model_, T_root_link_, t.base.link, t.base.point_link, &J_b_);
        J_a_ -= J_b_;
      }
      J_b_.noalias() = R_palm_root * J_a_;
      parameters_.add_free_columns(J_b_, t.weight, row, t.slots, J);
    }
    row += 3;
  }
  for (const DirectionTerm& t : directions_) {
    const Eigen::Vector3d d = R_palm_root * (T_root_link_[t.link].linear() * t.axis_link);
    Eigen::Map<Eigen::Vector3d>(residuals + row) =
        t.weight * (d - goals_.fingers[t.finger].directions_palm[t.goal_index]);
    if (J) {
      direction_jacobian(model_, T_root_link_, t.link, t.axis_link, &J_a_);
      J_b_.noalias() = R_palm_root * J_a_;
      parameters_.add_free_columns(J_b_, t.weight, row, t.slots, J);
    }
    row += 3;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------

RetargetCollisionCost::RetargetCollisionCost(const RobotModel& model, const HandMapping& mapping,
                                             const RetargetParameters& parameters)
    : model_(model), mapping_(mapping), parameters_(parameters) {
  TT_CHECK(!mapping.collision.pairs.empty(), "collision cost without capsule pairs");
  set_num_residuals(static_cast<int>(mapping.collision.group_pairs.size()));
  *mutable_parameter_block_sizes() = parameters.block_sizes();
  J_a_.resize(3, model.num_dofs());
  J_b_.resize(3, model.num_dofs());
  for (const auto& [a, b] : mapping.collision.pairs) {
    std::vector<int> slots = parameters.slots_moving(model, mapping.collision.capsules[a].link);
    const std::vector<int> other = parameters.slots_moving(model, mapping.collision.capsules[b].link);
    slots.insert(slots.end(), other.begin(), other.end());
    std::sort(slots.begin(), slots.end());
    slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
    pair_slots_.push_back(std::move(slots));
  }
  for (const auto& g : mapping.collision.group_pairs) {
    std::vector<int> slots;
    for (int i : g.pairs) slots.insert(slots.end(), pair_slots_[i].begin(), pair_slots_[i].end());
    std::sort(slots.begin(), slots.end());
    slots.erase(std::unique(slots.begin(), slots.end()), slots.end());
    group_slots_.push_back(std::move(slots));
  }
  penalties_.resize(mapping.collision.pairs.size());
  dpenalty_.assign(mapping.collision.pairs.size(), Eigen::RowVectorXd::Zero(model.num_dofs()));
}

std::vector<std::string> RetargetCollisionCost::residual_names() const {
  std::vector<std::string> names;
  for (const auto& g : mapping_.collision.group_pairs)
    names.push_back(str("collision ", mapping_.collision.groups[g.group_a], " / ",
                        mapping_.collision.groups[g.group_b]));
  return names;
}

bool RetargetCollisionCost::Evaluate(double const* const* parameters, double* residuals,
                                     double** jacobians) const {
  x_.resize(parameters_.num_x());
  parameters_.gather(parameters, x_.data());
  parameters_.q_from_x(x_.data(), &q_);
  forward_kinematics(model_, q_, &T_root_link_);
  double** J = jacobians;  // per block, (rows, block size); null blocks are constant
  if (J) parameters_.zero_jacobians(num_residuals(), J);
  const double sw = std::sqrt(mapping_.collision.weight);
  const double margin = mapping_.collision.margin_m;
  const auto& capsules = mapping_.collision.capsules;
  // Per capsule pair: p_i and, when active and wanted, dp_i/dq.
  for (size_t i = 0; i < mapping_.collision.pairs.size(); ++i) {
    const auto [ia, ib] = mapping_.collision.pairs[i];
    const CollisionCapsule& A = capsules[ia];
    const CollisionCapsule& B = capsules[ib];
    const Eigen::Isometry3d& TA = T_root_link_[A.link];
    const Eigen::Isometry3d& TB = T_root_link_[B.link];
    const Eigen::Vector3d a0 = TA * A.a_link, a1 = TA * A.b_link;
    const Eigen::Vector3d b0 = TB * B.a_link, b1 = TB * B.b_link;
    double s, t;
    const double dist = segment_closest_points(a0, a1, b0, b1, &s, &t);
    const double gap = dist - A.radius_m - B.radius_m;
    penalties_[i] = gap < margin ? sw * (margin - gap) : 0.0;
    if (J && penalties_[i] > 0.0) {
      if (dist > 1e-12) {
        const Eigen::Vector3d ca = a0 + s * (a1 - a0), cb = b0 + t * (b1 - b0);
        const Eigen::RowVector3d n = ((ca - cb) / dist).transpose();
        point_jacobian(model_, T_root_link_, A.link, A.a_link + s * (A.b_link - A.a_link), &J_a_);
        point_jacobian(model_, T_root_link_, B.link, B.a_link + t * (B.b_link - B.a_link), &J_b_);
        dpenalty_[i].noalias() = -sw * (n * (J_a_ - J_b_));
      } else {
        dpenalty_[i].setZero();  // crossing axes: no direction to push along
      }
    }
  }
  // Per group pair: r_G = |p_G|, dr_G = sum p_i dp_i / r_G.
  for (size_t g = 0; g < mapping_.collision.group_pairs.size(); ++g) {
    double sum = 0.0;
    for (int i : mapping_.collision.group_pairs[g].pairs) sum += penalties_[i] * penalties_[i];
    const double r = std::sqrt(sum);
    residuals[g] = r;
    if (!J || r <= 0.0) continue;
    dgap_.setZero(model_.num_dofs());
    for (int i : mapping_.collision.group_pairs[g].pairs)
      if (penalties_[i] > 0.0) dgap_ += (penalties_[i] / r) * dpenalty_[i];
    parameters_.add_free_columns(dgap_, 1.0, static_cast<int>(g), group_slots_[g], J);
  }
  return true;
}

}  // namespace transteleop
