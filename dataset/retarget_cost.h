// The retargeting objective as Ceres cost functions with analytic Jacobians
// (render/kinematics.h point_jacobian / direction_jacobian), on the parameter blocks of
// retarget_parameters.h (the free joint coordinates; the limits and couplings are the solver's,
// retarget_solver.h). Ceres minimizes 1/2 sum r^2 over the residuals:
//
// RetargetGoalCost, forward kinematics once per evaluation:
//   position goals   (3 each)  w (p(q) - g(q)),  g = anchor + offset  (retarget_goals.h), with
//                               anchor = base(q) (kMoving) or base(q_neutral) (kFixed);
//                               dr/dq = w (J_p - J_base) or w J_p
//   direction goals  (3 each)  w (R_palm_link(q) a - d*),  dr/dq = w J_dir
// RetargetCollisionCost, per capsule pair i the penalty residual
//   p_i = sqrt(w_col) max(0, m - gap_i(q)),  gap = |c_a - c_b| - r_a - r_b, c_a, c_b the closest
//   points of the two capsule axes. At a minimum of the segment distance its derivative through
//   the closest-point parameters vanishes (or they sit on a segment end and stay there), so
//   dgap/dq = n^T (J_ca - J_cb) with n = (c_a - c_b) / |c_a - c_b| and the points held fixed.
//   The residuals are one per group pair (thumb / index, ...), r_G = sqrt(sum_i in G p_i^2), with
//   dr_G = sum_i p_i dp_i / r_G (0 where r_G = 0): the cost 1/2 sum r_G^2 = 1/2 sum p_i^2 is the
//   per-pair one, in 10 rows instead of 90 for the Shadow hand (rarely more than one pair of a
//   group pair is active at once, so Gauss-Newton loses next to nothing).
// Positions and directions are in the palm link's frame; every joint between the root and the
// palm must be fixed (checked), so R_palm_root does not depend on x.
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "dataset/hand_mapping.h"
#include "dataset/retarget_goals.h"
#include "dataset/retarget_parameters.h"
#include "render/kinematics.h"
#include "render/robot_model.h"

namespace transteleop {

// Throws Error naming the joint when a joint between the root and the palm link is not fixed.
void check_palm_is_fixed(const RobotModel& model, const HandMapping& mapping);

// Which goal kinds the cost holds (the gradient tests check each kind alone).
struct RetargetGoalTerms {
  bool positions = true;
  bool directions = true;
};

class RetargetGoalCost : public ceres::CostFunction {
 public:
  // Everything passed in must outlive the cost. Goals start at zero offsets / +z directions.
  RetargetGoalCost(const RobotModel& model, const HandMapping& mapping,
                   const RetargetReference& reference, const RetargetParameters& parameters,
                   RetargetGoalTerms terms = {});

  void set_goals(const RetargetGoals& goals);  // copied
  // "index.ITIP position x", ... one per residual row.
  std::vector<std::string> residual_names() const;

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  struct PositionTerm {
    int finger, chain_index;
    RobotPoint point, base;
    bool moving_anchor;
    double weight;
    std::vector<int> slots;  // the slots that move the point (or its anchor)
  };
  struct DirectionTerm {
    int finger, goal_index, link;
    Eigen::Vector3d axis_link;
    double weight;
    std::vector<int> slots;
  };

  const RobotModel& model_;
  const HandMapping& mapping_;
  const RetargetReference& reference_;
  const RetargetParameters& parameters_;
  std::vector<PositionTerm> positions_;
  std::vector<DirectionTerm> directions_;
  RetargetGoals goals_;
  // Scratch (Evaluate is const; one cost object per thread).
  mutable std::vector<double> x_;  // (num_x)
  mutable Eigen::VectorXd q_;
  mutable LinkPoses T_root_link_;
  mutable Eigen::Matrix3Xd J_a_, J_b_;
};

class RetargetCollisionCost : public ceres::CostFunction {
 public:
  // The mapping must have at least one capsule pair.
  RetargetCollisionCost(const RobotModel& model, const HandMapping& mapping,
                        const RetargetParameters& parameters);

  std::vector<std::string> residual_names() const;  // "collision th / ff", ...

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const RobotModel& model_;
  const HandMapping& mapping_;
  const RetargetParameters& parameters_;
  mutable std::vector<double> x_;
  mutable Eigen::VectorXd q_;
  mutable LinkPoses T_root_link_;
  mutable Eigen::Matrix3Xd J_a_, J_b_;
  mutable Eigen::RowVectorXd dgap_;
  std::vector<std::vector<int>> pair_slots_;        // (pairs) slots moving either capsule
  std::vector<std::vector<int>> group_slots_;       // (group pairs) union over its pairs
  mutable std::vector<double> penalties_;          // (pairs) p_i
  mutable std::vector<Eigen::RowVectorXd> dpenalty_;  // (pairs) dp_i/dq, (n_dof) each
};

// Closest points of segments [a0, a1] and [b0, b1]: s, t in [0, 1] with c_a = a0 + s (a1 - a0),
// c_b = b0 + t (b1 - b0) minimizing |c_a - c_b|; returns that distance. Zero-length and parallel
// segments are handled (for parallel ones, one of the closest pairs).
double segment_closest_points(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                              const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, double* s,
                              double* t);

// Capsule surface gaps for every pair of mapping.collision.pairs (metres, < 0 = penetration) at
// the link poses T_root_link.
void capsule_gaps(const RobotModel& model, const HandMapping& mapping, const LinkPoses& T_root_link,
                  std::vector<double>* gaps_m);

}  // namespace transteleop
