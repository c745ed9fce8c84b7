// Solving the retargeting problem with Ceres: Levenberg-Marquardt on the goal cost (and, when
// asked, the collision cost) of retarget_cost.h, the joint limits as Ceres parameter bounds, the
// couplings q_lo <= q_hi exact, inside an active-set loop.
//
// Why the loop. Ceres' trust region meets a bound by projecting the step onto the box, but judges
// the step by the decrease the unprojected step promised; with a joint pressing on its limit (a
// straight finger on J3 = 0, J1 = J2 on a curled one) every step looks poor, the trust region
// shrinks and the solver crawls for dozens of iterations. So:
//   - Ceres solves over the free coordinates, through a Manifold (ActiveSetManifold) that holds
//     some coordinates at their bound and ties each active coupling (q_lo = q_hi move together);
//   - an iteration callback ends a round as soon as a free coordinate reaches a bound or an untied
//     coupling is violated;
//   - between rounds, with g = J^T r the gradient of the cost (ambient coordinates): a coordinate
//     on a bound is held while -g points out of the box and released when it points in; a
//     violated coupling is projected (both to their mean) and tied; a tied coupling is released
//     when separating the two (raising q_hi, lowering q_lo) lowers the cost, g_hi - g_lo < 0;
//     a tied pair on a bound is held as a whole;
//   - until a round converges with no change to the set (or the round or iteration budget ends).
// With the set right, each round is plain unconstrained LM in a subspace (quadratic convergence
// near zero-residual solutions). The solution always satisfies the limits and the couplings.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "dataset/hand_mapping.h"
#include "dataset/retarget_goals.h"
#include "dataset/retarget_parameters.h"
#include "render/robot_model.h"

namespace transteleop {

struct RetargetSolverOptions {
  int max_iterations = 30;  // Ceres iterations over all rounds of one solve
  int max_rounds = 6;
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-6;
  bool dense_qr = false;  // DENSE_QR, else DENSE_NORMAL_CHOLESKY
};

class RetargetSolver {
 public:
  // Builds the Ceres problems once. `model`, `mapping` and `reference` must outlive the solver.
  RetargetSolver(const RobotModel& model, const HandMapping& mapping,
                 const RetargetReference& reference, const RetargetSolverOptions& options);
  ~RetargetSolver();
  RetargetSolver(const RetargetSolver&) = delete;
  RetargetSolver& operator=(const RetargetSolver&) = delete;

  void set_goals(const RetargetGoals& goals);
  // Whether the mapping asks for collision solves (mode not off, capsule pairs, weight > 0).
  bool has_collision() const;

  struct Outcome {
    Eigen::VectorXd q;  // (n_dof)
    double cost = 0.0;  // final 1/2 sum r^2 (with the collision terms when collision)
    int iterations = 0;
    int rounds = 0;
  };
  // From q_start (clamped into the limits, couplings projected), with or without the collision
  // cost (with: has_collision() must be true).
  Outcome solve(const Eigen::VectorXd& q_start, bool collision);

  const RetargetParameters& parameters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace transteleop
