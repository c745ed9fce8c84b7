#include "dataset/retargeter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/error.h"
#include "core/text_match.h"
#include "dataset/retarget_cost.h"
#include "dataset/retarget_parameters.h"
#include "dataset/retarget_solver.h"
#include "render/kinematics.h"

namespace transteleop {

RetargetOptions read_retarget_options(ConfigReader reader) {
  RetargetOptions o;
  const std::string where = reader.where();
  const std::string warm = reader.get<std::string>("warm_start", "nearest_seed");
  if (warm == "nearest_seed") {
    o.warm_start = WarmStart::kNearestSeed;
  } else if (warm == "previous") {
    o.warm_start = WarmStart::kPrevious;
  } else {
    throw Error(str(where, ": key 'warm_start' expects nearest_seed or previous, found '", warm,
                    "'", did_you_mean(warm, {"nearest_seed", "previous"})));
  }
  o.max_iterations = reader.get<int>("max_iterations", o.max_iterations);
  if (o.max_iterations < 1)
    throw Error(str(where, ": key 'max_iterations' must be >= 1, found ", o.max_iterations));
  o.max_rounds = reader.get<int>("max_rounds", o.max_rounds);
  if (o.max_rounds < 1)
    throw Error(str(where, ": key 'max_rounds' must be >= 1, found ", o.max_rounds));
  o.function_tolerance = reader.get<double>("function_tolerance", o.function_tolerance);
  o.gradient_tolerance = reader.get<double>("gradient_tolerance", o.gradient_tolerance);
  o.parameter_tolerance = reader.get<double>("parameter_tolerance", o.parameter_tolerance);
  for (double tol : {o.function_tolerance, o.gradient_tolerance, o.parameter_tolerance}) {
    if (!(tol >= 0.0)) throw Error(str(where, ": tolerances must be >= 0, found ", tol));
  }
  const std::string solver = reader.get<std::string>("linear_solver", "dense_normal_cholesky");
  if (solver == "dense_qr") {
    o.dense_qr = true;
  } else if (solver == "dense_normal_cholesky") {
    o.dense_qr = false;
  } else {
    throw Error(str(where, ": key 'linear_solver' expects dense_qr or dense_normal_cholesky, ",
                    "found '", solver, "'",
                    did_you_mean(solver, {"dense_qr", "dense_normal_cholesky"})));
  }
  o.reject_tip_error_mm = reader.get<double>("reject_tip_error_mm", o.reject_tip_error_mm);
  if (!(o.reject_tip_error_mm > 0.0)) {
    throw Error(str(where, ": key 'reject_tip_error_mm' must be > 0, found ",
                    o.reject_tip_error_mm));
  }
  o.rejected_restarts = reader.get<int>("rejected_restarts", o.rejected_restarts);
  if (o.rejected_restarts < 0)
    throw Error(str(where, ": key 'rejected_restarts' must be >= 0, found ", o.rejected_restarts));
  reader.finish();
  return o;
}

Retargeter::Retargeter(const RobotModel& model, const HandMapping& mapping, RetargetOptions options)
    : model_(model),
      mapping_(mapping),
      options_(options),
      reference_(measure_retarget_reference(model, mapping)) {
  TT_CHECK(mapping.lower_limits.size() == model.num_dofs(), "mapping was read for another model");
  RetargetSolverOptions solver_options;
  solver_options.max_iterations = options_.max_iterations;
  solver_options.max_rounds = options_.max_rounds;
  solver_options.function_tolerance = options_.function_tolerance;
  solver_options.gradient_tolerance = options_.gradient_tolerance;
  solver_options.parameter_tolerance = options_.parameter_tolerance;
  solver_options.dense_qr = options_.dense_qr;
  solver_ = std::make_unique<RetargetSolver>(model, mapping_, reference_, solver_options);
  for (const FingerMapping& finger : mapping.fingers) {
    for (const PositionGoalSpec& g : finger.position_goals)
      goal_names_.push_back(str(finger.name, ".", bighand_keypoint_name(finger.chain[g.chain_index]),
                                " position"));
    for (const DirectionGoalSpec& g : finger.direction_goals)
      goal_names_.push_back(str(finger.name, ".", model.link(g.link).name, " direction"));
  }
  set_seeds({});
}

Retargeter::~Retargeter() = default;

void Retargeter::set_seeds(std::vector<Eigen::VectorXd> q_seeds) {
  if (q_seeds.empty()) q_seeds.push_back(reference_.q_neutral);
  seeds_.clear();
  seed_tips_palm_m_.clear();
  LinkPoses T_root_link;
  for (Eigen::VectorXd q : q_seeds) {
    TT_CHECK(q.size() == model_.num_dofs(), "seed has ", q.size(), " values, model has ",
             model_.num_dofs());
    for (int i = 0; i < q.size(); ++i)
      q[i] = std::clamp(q[i], mapping_.lower_limits[i], mapping_.upper_limits[i]);
    for (const FixedJoint& f : mapping_.fixed_joints) q[f.dof] = f.value;
    // The seed's position-goal points relative to their anchors, palm frame, in goal order; a
    // retarget compares them with the goal offsets.
    forward_kinematics(model_, q, &T_root_link);
    const Eigen::Isometry3d T_palm_root = T_root_link[mapping_.palm_link].inverse();
    std::vector<Eigen::Vector3d> rel;
    for (size_t f = 0; f < mapping_.fingers.size(); ++f) {
      const FingerMapping& finger = mapping_.fingers[f];
      const RobotPoint& base = finger.robot_chain[0];
      const Eigen::Vector3d anchor = finger.anchor == ChainAnchor::kMoving
                                         ? Eigen::Vector3d(T_palm_root * (T_root_link[base.link] * base.point_link))
                                         : reference_.chain_points_palm_m[f][0];
      for (const PositionGoalSpec& g : finger.position_goals) {
        const RobotPoint& p = finger.robot_chain[g.chain_index];
        rel.push_back(T_palm_root * (T_root_link[p.link] * p.point_link) - anchor);
      }
    }
    seeds_.push_back(std::move(q));
    seed_tips_palm_m_.push_back(std::move(rel));
  }
}

std::vector<int> Retargeter::seeds_by_distance() const {
  // Weighted squared distance between each seed's goal points and the goals.
  std::vector<double> distance(seeds_.size(), 0.0);
  for (size_t s = 0; s < seeds_.size(); ++s) {
    int k = 0;
    for (size_t f = 0; f < mapping_.fingers.size(); ++f) {
      for (const PositionGoalSpec& g : mapping_.fingers[f].position_goals) {
        const Eigen::Vector3d& offset = goals_.fingers[f].offsets_palm_m[g.chain_index];
        distance[s] += g.weight * g.weight * (seed_tips_palm_m_[s][k++] - offset).squaredNorm();
      }
    }
  }
  std::vector<int> order(seeds_.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return distance[a] < distance[b]; });
  return order;
}

RetargetResult Retargeter::solve_from(const Eigen::VectorXd& q_start, int seed_index) {
  auto run = [&](const Eigen::VectorXd& q0, bool collision, RetargetResult* r) {
    const RetargetSolver::Outcome out = solver_->solve(q0, collision);
    r->iterations += out.iterations;
    r->rounds += out.rounds;
    r->solves += 1;
    r->cost = out.cost;
    r->q = out.q;
    r->collision_solve = collision;
    evaluate_result(r);
  };
  RetargetResult result;
  result.seed_index = seed_index;
  const bool collision = solver_->has_collision();
  const CollisionMode mode = mapping_.collision.mode;
  run(q_start, collision && mode == CollisionMode::kAlways, &result);
  if (collision && mode == CollisionMode::kWhenColliding && result.min_capsule_gap_m < 0.0) {
    const Eigen::VectorXd q_first = result.q;
    run(q_first, true, &result);
    stats_.collision_solves += 1;
  }
  return result;
}

void Retargeter::evaluate_result(RetargetResult* r) {
  forward_kinematics(model_, r->q, &T_root_link_);
  const Eigen::Isometry3d T_palm_root = T_root_link_[mapping_.palm_link].inverse();
  auto to_palm = [&](const RobotPoint& p) {
    return Eigen::Vector3d(T_palm_root * (T_root_link_[p.link] * p.point_link));
  };
  r->goal_errors.clear();
  r->tip_errors_mm.clear();
  r->max_tip_error_mm = 0.0;
  for (size_t f = 0; f < mapping_.fingers.size(); ++f) {
    const FingerMapping& finger = mapping_.fingers[f];
    const FingerGoals& g = goals_.fingers[f];
    const Eigen::Vector3d anchor = finger.anchor == ChainAnchor::kMoving
                                       ? to_palm(finger.robot_chain[0])
                                       : reference_.chain_points_palm_m[f][0];
    for (const PositionGoalSpec& spec : finger.position_goals) {
      r->goal_errors.push_back(
          (to_palm(finger.robot_chain[spec.chain_index]) - anchor - g.offsets_palm_m[spec.chain_index])
              .norm());
    }
    for (size_t d = 0; d < finger.direction_goals.size(); ++d) {
      const DirectionGoalSpec& spec = finger.direction_goals[d];
      const Eigen::Vector3d dir =
          T_palm_root.linear() * (T_root_link_[spec.link].linear() * spec.axis_link);
      r->goal_errors.push_back((dir - g.directions_palm[d]).norm());
    }
    const int tip = finger.tip_index();
    const double tip_mm =
        1e3 * (to_palm(finger.robot_chain[tip]) - anchor - g.offsets_palm_m[tip]).norm();
    r->tip_errors_mm.push_back(tip_mm);
    r->max_tip_error_mm = std::max(r->max_tip_error_mm, tip_mm);
  }
  capsule_gaps(model_, mapping_, T_root_link_, &gaps_);
  r->min_capsule_gap_m = std::numeric_limits<double>::infinity();
  for (double gap : gaps_) r->min_capsule_gap_m = std::min(r->min_capsule_gap_m, gap);
  r->joints_rad.resize(static_cast<int>(mapping_.output_dofs.size()));
  for (size_t i = 0; i < mapping_.output_dofs.size(); ++i)
    r->joints_rad[static_cast<int>(i)] = r->q[mapping_.output_dofs[i]];
  r->rejected = r->max_tip_error_mm > options_.reject_tip_error_mm;
}

RetargetResult Retargeter::retarget_from(const HumanKeypoints& human_keypoints_m,
                                         const Eigen::VectorXd& q_start) {
  TT_CHECK(q_start.size() == model_.num_dofs(), "start q has ", q_start.size(),
           " values, model has ", model_.num_dofs());
  compute_retarget_goals(mapping_, reference_, human_keypoints_m, &goals_);
  solver_->set_goals(goals_);
  RetargetResult result = solve_from(q_start, -1);
  stats_.pairs += 1;
  stats_.iterations += result.iterations;
  stats_.rounds += result.rounds;
  if (result.rejected) stats_.rejected += 1;
  return result;
}

RetargetResult Retargeter::retarget(const HumanKeypoints& human_keypoints_m) {
  compute_retarget_goals(mapping_, reference_, human_keypoints_m, &goals_);
  solver_->set_goals(goals_);
  const std::vector<int> order = seeds_by_distance();

  RetargetResult best;
  int next_seed = 0;
  if (options_.warm_start == WarmStart::kPrevious && has_previous_) {
    best = solve_from(previous_q_, -1);
  } else {
    best = solve_from(seeds_[order[next_seed]], order[next_seed]);
    ++next_seed;
  }
  // Restarts only for rejected pairs: from the next nearest seeds, keeping the lowest cost.
  int iterations = best.iterations, solves = best.solves, rounds = best.rounds;
  for (int restart = 0; best.rejected && restart < options_.rejected_restarts &&
                        next_seed < static_cast<int>(order.size());
       ++restart, ++next_seed) {
    RetargetResult other = solve_from(seeds_[order[next_seed]], order[next_seed]);
    iterations += other.iterations;
    solves += other.solves;
    rounds += other.rounds;
    stats_.restarts += 1;
    if (other.cost < best.cost) best = std::move(other);
  }
  best.iterations = iterations;
  best.solves = solves;
  best.rounds = rounds;

  previous_q_ = best.q;
  has_previous_ = true;
  stats_.pairs += 1;
  stats_.iterations += best.iterations;
  stats_.rounds += best.rounds;
  if (best.rejected) stats_.rejected += 1;
  return best;
}

}  // namespace transteleop
