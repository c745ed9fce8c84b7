// IK retargeting of human keypoints to a robot hand, solved with Ceres (BioIK's goals, docs/paper_facts.md
// section 4): goals from retarget_goals.h, objective from retarget_cost.h, joint limits as Ceres
// parameter bounds and the J1 <= J2 coupling built into the parameters (retarget_parameters.h),
// the capsule self-collision penalty in a second solve when the first solution collides, a warm
// start from the nearest seed configuration (or the previous solution).
//
// One Retargeter per thread (it owns the Ceres problem and scratch buffers); the RobotModel and
// the HandMapping are shared read-only and must outlive it.
//
// Determinism: with WarmStart::kNearestSeed (the default) a result is a pure function of the
// keypoints, the seeds and the options: use it when sample i must not depend on which samples a
// thread did before (sharded generation). kPrevious starts from the last solution (faster on
// sequences such as a recording, but history-dependent).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "dataset/hand_mapping.h"
#include "dataset/retarget_goals.h"
#include "render/kinematics.h"
#include "render/robot_model.h"

namespace transteleop {

class RetargetSolver;

enum class WarmStart {
  kNearestSeed,  // the seed whose fingertips (FK, palm frame) are nearest the tip goals
  kPrevious,     // the previous solution of this Retargeter (the nearest seed for the first)
};

struct RetargetOptions {
  WarmStart warm_start = WarmStart::kNearestSeed;
  // The Ceres solve (retarget_solver.h): Levenberg-Marquardt iterations per solve (all active-set
  // rounds together), tolerances, linear solver.
  int max_iterations = 30;
  int max_rounds = 10;  // active-set rounds per solve
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-6;
  bool dense_qr = false;  // DENSE_QR; false: DENSE_NORMAL_CHOLESKY (faster here, same results)
  // A pair is rejected when its largest fingertip error exceeds this (mm). Tip errors come from
  // human poses the robot cannot take (limits, J1 <= J2, proportions), not from the solver, so
  // the threshold says how far from the human's intent a label may be. See
  // docs/new_robot_hand.md for the measured distribution that led to the default.
  double reject_tip_error_mm = 15.0;
  // When the best solution is rejected, solve again from up to this many other seeds (next
  // nearest first) and keep the best.
  int rejected_restarts = 1;
};

// Reads the keys of docs/new_robot_hand.md ("retarget" section): warm_start (nearest_seed |
// previous), max_iterations, max_rounds, function_tolerance, gradient_tolerance, parameter_tolerance,
// linear_solver (dense_qr | dense_normal_cholesky), reject_tip_error_mm, rejected_restarts.
// Calls reader.finish().
RetargetOptions read_retarget_options(ConfigReader reader);

struct RetargetResult {
  Eigen::VectorXd q;           // (n_dof) model order; fixed joints at their values
  Eigen::VectorXd joints_rad;  // (output size) mapping.output_joint_names order (Shadow: the 22
                               //  joints of docs/paper_facts.md section 3)
  // Per goal (Retargeter::goal_names() order: every finger's position goals, then its direction
  // goals): the unweighted error, metres for positions, |d - d*| (unitless) for directions.
  std::vector<double> goal_errors;
  std::vector<double> tip_errors_mm;  // per finger, mapping order: |tip(q) - tip goal|
  double max_tip_error_mm = 0.0;
  double cost = 0.0;          // final Ceres cost of the kept solve (1/2 sum r^2)
  int iterations = 0;         // Ceres iterations over every solve of this pair
  int solves = 0;             // 1 + collision re-solve + restarts
  int rounds = 0;             // active-set rounds (Ceres solves) over every solve of this pair
  bool collision_solve = false;  // the collision penalty was on for the kept solution
  double min_capsule_gap_m = 0.0;  // at the solution; +inf without capsules; < 0 penetration
  bool rejected = false;      // max_tip_error_mm > options.reject_tip_error_mm
  int seed_index = -1;        // the seed the kept solve started from (-1: previous solution)
};

// Running totals of one Retargeter (for the generator's and the bench's reports).
struct RetargetStats {
  long pairs = 0;
  long rejected = 0;
  long collision_solves = 0;
  long restarts = 0;
  long iterations = 0;
  long rounds = 0;
};

class Retargeter {
 public:
  // Measures the reference (retarget_goals.h) and builds the problem. Seeds start as
  // {the neutral configuration}.
  Retargeter(const RobotModel& model, const HandMapping& mapping, RetargetOptions options = {});
  ~Retargeter();
  Retargeter(const Retargeter&) = delete;
  Retargeter& operator=(const Retargeter&) = delete;

  // 21 BigHand keypoints, metres, in any frame. Throws Error for a degenerate palm or zero-length
  // bones (compute_retarget_goals); everything else is reported in the result.
  RetargetResult retarget(const HumanKeypoints& human_keypoints_m);
  // The same from an explicit start q (n_dof), ignoring the warm-start rule and the restarts.
  RetargetResult retarget_from(const HumanKeypoints& human_keypoints_m,
                               const Eigen::VectorXd& q_start);

  // Seed configurations for the warm start, (n_dof) each; clamped into the mapping's limits.
  // Replaces the list; an empty list means {neutral}.
  void set_seeds(std::vector<Eigen::VectorXd> q_seeds);
  const std::vector<Eigen::VectorXd>& seeds() const { return seeds_; }
  // Forgets the previous solution (kPrevious starts from the nearest seed again).
  void reset_previous() { has_previous_ = false; }

  // "index.ITIP position", "index.rh_ffproximal direction", ... (RetargetResult::goal_errors).
  const std::vector<std::string>& goal_names() const { return goal_names_; }
  const RobotModel& model() const { return model_; }
  const HandMapping& mapping() const { return mapping_; }
  const RetargetReference& reference() const { return reference_; }
  const RetargetOptions& options() const { return options_; }
  const RetargetGoals& last_goals() const { return goals_; }
  const RetargetStats& stats() const { return stats_; }

 private:
  RetargetResult solve_from(const Eigen::VectorXd& q_start, int seed_index);
  void evaluate_result(RetargetResult* result);
  std::vector<int> seeds_by_distance() const;

  const RobotModel& model_;
  const HandMapping& mapping_;
  RetargetOptions options_;
  RetargetReference reference_;
  RetargetGoals goals_;
  std::vector<std::string> goal_names_;
  std::vector<Eigen::VectorXd> seeds_;
  std::vector<std::vector<Eigen::Vector3d>> seed_tips_palm_m_;  // per seed, per finger
  Eigen::VectorXd previous_q_;
  bool has_previous_ = false;
  RetargetStats stats_;
  std::unique_ptr<RetargetSolver> solver_;
  LinkPoses T_root_link_;     // scratch of evaluate_result
  std::vector<double> gaps_;  // scratch of evaluate_result
};

}  // namespace transteleop
