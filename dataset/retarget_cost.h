// The retargeting objective as one Ceres cost function with analytic Jacobians
// (render/kinematics.h point_jacobian / direction_jacobian): forward kinematics runs once per
// evaluation and every term reads the same link poses.
//
// Parameters: one block x of the free coordinates (every dof of the model except the mapping's
// fixed joints, in model order; 22 for the Shadow hand); q = q_template with x written into the
// free coordinates.
//
// Residuals, in this order (Ceres minimizes 1/2 sum r^2):
//   position goals   (3 each)  w (p(q) - g(q)),         g = anchor + offset  (retarget_goals.h)
//                               with anchor = base(q) (kMoving) or base(q_neutral) (kFixed);
//                               J = w (J_p - J_base) or w J_p
//   direction goals  (3 each)  w (R_palm_link(q) a - d*),  J = w direction_jacobian
//   couplings        (1 each)  w_c max(0, q_lo - q_hi),     J = +-w_c where active
//   collision pairs  (1 each)  sqrt(w_col) max(0, m - gap(q)), gap = |c_a - c_b| - r_a - r_b with
//                               c_a, c_b the closest points of the two capsule axes (at a minimum
//                               of the segment distance its derivative through the closest-point
//                               parameters vanishes, so J = -sqrt(w_col) n^T (J_ca - J_cb),
//                               n = (c_a - c_b) / |c_a - c_b|)
// All positions are in the palm link's frame: the residuals are expressed relative to the palm,
// so a moving palm (non-fixed wrist) would not shift the goals.
#pragma once

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <vector>

#include "dataset/hand_mapping.h"
#include "dataset/retarget_goals.h"
#include "render/kinematics.h"
#include "render/robot_model.h"

namespace transteleop {

// Which terms the cost function holds (the gradient tests check each kind alone).
struct RetargetCostTerms {
  bool positions = true;
  bool directions = true;
  bool couplings = true;
  bool collisions = true;
};

class RetargetCost : public ceres::CostFunction {
 public:
  // `model` and `mapping` must outlive the cost. The residual count is fixed here; the goals,
  // the collision weight and the fixed coordinates change between solves without rebuilding.
  RetargetCost(const RobotModel& model, const HandMapping& mapping,
               const RetargetReference& reference, RetargetCostTerms terms = {});

  // The goals the next evaluations use (copied).
  void set_goals(const RetargetGoals& goals);
  // 0 switches the collision residuals off (they stay in the problem as zeros).
  void set_collision_weight(double weight) { collision_weight_ = weight; }
  double collision_weight() const { return collision_weight_; }

  int num_free() const { return static_cast<int>(free_dofs_.size()); }
  const std::vector<int>& free_dofs() const { return free_dofs_; }
  // q (n_dof) <-> x (num_free): the fixed coordinates come from the template (fixed joints at
  // their values).
  Eigen::VectorXd q_from_free(const double* x) const;
  void free_from_q(const Eigen::VectorXd& q, double* x) const;

  // What each residual row is, e.g. "index.ITIP position x", for messages and tests.
  std::vector<std::string> residual_names() const;
  // Index ranges of the term kinds in the residual vector.
  int position_begin() const { return 0; }
  int direction_begin() const { return direction_begin_; }
  int coupling_begin() const { return coupling_begin_; }
  int collision_begin() const { return collision_begin_; }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  struct PositionTerm {
    int finger, chain_index;
    RobotPoint point, base;
    bool moving_anchor;
    double weight;
  };
  struct DirectionTerm {
    int finger, goal_index;
    int link;
    Eigen::Vector3d axis_link;
    double weight;
  };

  const RobotModel& model_;
  const HandMapping& mapping_;
  const RetargetReference& reference_;
  std::vector<int> free_dofs_;                 // q index of each x coordinate
  std::vector<int> free_of_dof_;               // (n_dof) x index or -1
  Eigen::VectorXd q_template_;                 // (n_dof)
  std::vector<PositionTerm> positions_;
  std::vector<DirectionTerm> directions_;
  bool use_couplings_ = true, use_collisions_ = true;
  int direction_begin_ = 0, coupling_begin_ = 0, collision_begin_ = 0;
  double collision_weight_ = 0.0;
  RetargetGoals goals_;

  // Scratch, reused (Evaluate is const and single-threaded per cost object: one per Retargeter).
  mutable Eigen::VectorXd q_;
  mutable LinkPoses T_root_link_;
  mutable Eigen::Matrix3Xd J_a_, J_b_;
};

// Closest points of segments [a0, a1] and [b0, b1]: s, t in [0, 1] with c_a = a0 + s (a1 - a0),
// c_b = b0 + t (b1 - b0) minimizing |c_a - c_b|. Degenerate (zero-length or parallel) segments
// are handled; returns the distance.
double segment_closest_points(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                              const Eigen::Vector3d& b0, const Eigen::Vector3d& b1, double* s,
                              double* t);

// Capsule surface gaps at q for every pair of mapping.collision.pairs (metres, < 0 =
// penetration), using *T_root_link as scratch.
void capsule_gaps(const RobotModel& model, const HandMapping& mapping, const LinkPoses& T_root_link,
                  std::vector<double>* gaps_m);

}  // namespace transteleop
