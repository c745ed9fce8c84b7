#include "dataset/retarget_solver.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "dataset/retarget_cost.h"

namespace transteleop {
namespace {

// A tied coupling block (q_lo, q_hi) = (a, a) + (d, d): both move by the one tangent coordinate.
class TieManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 2; }
  int TangentSize() const override { return 1; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    x_plus_delta[0] = x[0] + delta[0];
    x_plus_delta[1] = x[1] + delta[0];
    return true;
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {  // (2, 1)
    jacobian[0] = jacobian[1] = 1.0;
    return true;
  }
  bool RightMultiplyByPlusJacobian(const double* /*x*/, const int num_rows,
                                   const double* ambient_matrix,
                                   double* tangent_matrix) const override {
    for (int r = 0; r < num_rows; ++r)
      tangent_matrix[r] = ambient_matrix[2 * r] + ambient_matrix[2 * r + 1];
    return true;
  }
  // The least-squares tangent step: the mean of the two differences.
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    y_minus_x[0] = 0.5 * ((y[0] - x[0]) + (y[1] - x[1]));
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {  // (1, 2)
    jacobian[0] = jacobian[1] = 0.5;
    return true;
  }
};

ceres::Problem::Options problem_options() {
  ceres::Problem::Options o;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return o;
}

}  // namespace

struct RetargetSolver::Impl : public ceres::IterationCallback {
  Impl(const RobotModel& model, const HandMapping& mapping, const RetargetReference& reference,
       const RetargetSolverOptions& opts)
      : options(opts),
        parameters(model, mapping, reference.q_neutral),
        goal_cost(model, mapping, reference, parameters),
        goals(problem_options()),
        with_collision(problem_options()) {
    const int n = parameters.num_x();
    x.resize(n);
    blocks = parameters.block_pointers(x.data());
    hold_lower = std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{0});
    hold_upper = std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{1});
    held.assign(n, false);
    blocked_count.assign(n, 0);
    tied.assign(parameters.coupled_slots().size(), false);
    parameters.x_from_q(reference.q_neutral, x.data());
    add_block(&goals, &goal_cost);
    if (!mapping.collision.pairs.empty() && mapping.collision.mode != CollisionMode::kOff &&
        mapping.collision.weight > 0.0) {
      collision_cost = std::make_unique<RetargetCollisionCost>(model, mapping, parameters);
      add_block(&with_collision, &goal_cost);
      add_block(&with_collision, collision_cost.get());
    }
    solver_options.linear_solver_type =
        options.dense_qr ? ceres::DENSE_QR : ceres::DENSE_NORMAL_CHOLESKY;
    solver_options.function_tolerance = options.function_tolerance;
    solver_options.gradient_tolerance = options.gradient_tolerance;
    solver_options.parameter_tolerance = options.parameter_tolerance;
    solver_options.num_threads = 1;
    solver_options.logging_type = ceres::SILENT;
    solver_options.minimizer_progress_to_stdout = false;
    solver_options.update_state_every_iteration = true;  // the callback reads x
    // With bounds, Ceres follows every trust-region step with a projected Armijo line search.
    // Its default cubic interpolation evaluates the Jacobian at every trial point; quadratic
    // interpolation needs only costs there (f(0), f'(0) are known): the same steps at a fraction
    // of the evaluations.
    solver_options.line_search_interpolation_type = ceres::QUADRATIC;
    solver_options.callbacks.push_back(this);
    std::string why;
    TT_CHECK(solver_options.IsValid(&why), why);
  }

  void add_block(ceres::Problem* problem, ceres::CostFunction* cost) {
    problem->AddResidualBlock(cost, nullptr, blocks);
    for (const RetargetParameters::Block& b : parameters.blocks()) {
      for (int j = 0; j < b.size; ++j) {
        const int i = b.offset + j;
        if (std::isfinite(parameters.lower_x()[i]))
          problem->SetParameterLowerBound(x.data() + b.offset, j, parameters.lower_x()[i]);
        if (std::isfinite(parameters.upper_x()[i]))
          problem->SetParameterUpperBound(x.data() + b.offset, j, parameters.upper_x()[i]);
      }
    }
  }

  bool at_lower(int i) const {
    return x[i] <= parameters.lower_x()[i] + kBoundTolerance;
  }
  bool at_upper(int i) const {
    return x[i] >= parameters.upper_x()[i] - kBoundTolerance;
  }

  // Ends a round as soon as a free coordinate is on a bound after a step (Ceres projected the step
  // there) or an untied coupling is violated: both are blocking constraints to add.
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0) return ceres::SOLVER_CONTINUE;
    bool blocked = false;
    for (int i = 0; i < parameters.num_x() && !blocked; ++i)
      blocked = !held[i] && (at_lower(i) || at_upper(i));
    const auto& pairs = parameters.coupled_slots();
    for (size_t c = 0; c < pairs.size() && !blocked; ++c)
      blocked = !tied[c] && x[pairs[c].first] > x[pairs[c].second] + kCouplingTolerance;
    return blocked ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

  // q_lo > q_hi: both to their mean (the nearest point of the half-space), kept in the box.
  void project_coupling(int c) {
    const auto [lo, hi] = parameters.coupled_slots()[c];
    const double mean = 0.5 * (x[lo] + x[hi]);
    x[lo] = std::clamp(mean, parameters.lower_x()[lo], parameters.upper_x()[lo]);
    x[hi] = std::clamp(mean, parameters.lower_x()[hi], parameters.upper_x()[hi]);
    x[lo] = std::min(x[lo], x[hi]);
  }

  // g = J^T r of the active costs at x, (num_x).
  void gradient(bool collision) {
    const int n = parameters.num_x();
    g.setZero(n);
    const ceres::CostFunction* costs[] = {&goal_cost, collision ? collision_cost.get() : nullptr};
    const auto& layout = parameters.blocks();
    for (const ceres::CostFunction* cost : costs) {
      if (!cost) continue;
      const int m = cost->num_residuals();
      residuals.resize(m);
      jacobian.resize(static_cast<size_t>(m) * n);
      block_jacobians.clear();
      for (const RetargetParameters::Block& b : layout)
        block_jacobians.push_back(jacobian.data() + static_cast<size_t>(m) * b.offset);
      cost->Evaluate(blocks.data(), residuals.data(), block_jacobians.data());
      for (const RetargetParameters::Block& b : layout) {
        const double* J = jacobian.data() + static_cast<size_t>(m) * b.offset;  // (m, size)
        for (int r = 0; r < m; ++r)
          for (int j = 0; j < b.size; ++j) g[b.offset + j] += J[r * b.size + j] * residuals[r];
      }
    }
  }

  // Tied couplings as a partner map: partner[i] = the other slot of i's tied coupling, or -1.
  std::vector<int> tied_partners() const {
    std::vector<int> partner(parameters.num_x(), -1);
    const auto& pairs = parameters.coupled_slots();
    for (size_t c = 0; c < pairs.size(); ++c) {
      if (!tied[c]) continue;
      partner[pairs[c].first] = pairs[c].second;
      partner[pairs[c].second] = pairs[c].first;
    }
    return partner;
  }

  // Adds the blocking constraints: every violated coupling is projected and tied; a free
  // coordinate on a bound is held (a tied pair as a whole) when the gradient presses it outward
  // or when it is blocked for the second time in this solve (the Gauss-Newton step keeps pushing
  // it out though the gradient points in; far from the solution the first steps overshoot onto
  // many bounds, which must not all be held at once). Needs g at x. Returns whether anything
  // was added.
  bool add_blocking() {
    bool added = false;
    const auto& pairs = parameters.coupled_slots();
    for (size_t c = 0; c < pairs.size(); ++c) {
      if (!tied[c] && x[pairs[c].first] > x[pairs[c].second] + kCouplingTolerance) {
        project_coupling(static_cast<int>(c));
        tied[c] = added = true;
      }
    }
    const std::vector<int> partner = tied_partners();
    for (int i = 0; i < parameters.num_x(); ++i) {
      if (held[i] || !(at_lower(i) || at_upper(i))) continue;
      const double gi = partner[i] >= 0 ? g[i] + g[partner[i]] : g[i];
      if (!at_bound_outward(i, gi) && ++blocked_count[i] < 2) continue;
      held[i] = added = true;
      if (partner[i] >= 0) held[partner[i]] = true;
    }
    return added;
  }

  // At a minimizer over the free coordinates: releases the constraints whose multiplier has the
  // wrong sign (with g the gradient): a held coordinate whose descent direction -g points into
  // the box; a tied coupling that separating (q_hi up, q_lo down) would improve, g_hi < g_lo.
  // Returns whether anything was released.
  bool release_by_gradient() {
    bool released = false;
    const auto& pairs = parameters.coupled_slots();
    for (size_t c = 0; c < pairs.size(); ++c) {
      const auto [lo, hi] = pairs[c];
      if (tied[c] && !held[lo] && !held[hi] && g[hi] - g[lo] < 0.0) {
        tied[c] = false;
        released = true;
      }
    }
    const std::vector<int> partner = tied_partners();
    for (int i = 0; i < parameters.num_x(); ++i) {
      if (!held[i]) continue;
      // A tied pair moves as one coordinate with gradient g_lo + g_hi.
      const double gi = partner[i] >= 0 ? g[i] + g[partner[i]] : g[i];
      const bool inward = (at_lower(i) && gi < 0.0) || (at_upper(i) && gi > 0.0);
      if (inward && (partner[i] < 0 || !at_bound_outward(partner[i], gi))) {
        held[i] = false;
        released = true;
      }
    }
    return released;
  }
  bool at_bound_outward(int i, double gi) const {
    return (at_lower(i) && gi > 0.0) || (at_upper(i) && gi < 0.0);
  }

  // The starting set: coordinates on a bound that the gradient presses outward are held, and
  // couplings on their constraint (q_lo = q_hi) that the gradient would violate (g_lo < g_hi)
  // are tied.
  void initial_active_set() {
    std::fill(held.begin(), held.end(), false);
    std::fill(tied.begin(), tied.end(), false);
    const auto& pairs = parameters.coupled_slots();
    for (size_t c = 0; c < pairs.size(); ++c) {
      const auto [lo, hi] = pairs[c];
      tied[c] = x[lo] >= x[hi] - kCouplingTolerance && g[lo] < g[hi];
    }
    const std::vector<int> partner = tied_partners();
    for (int i = 0; i < parameters.num_x(); ++i) {
      const double gi = partner[i] >= 0 ? g[i] + g[partner[i]] : g[i];
      if (at_bound_outward(i, gi)) {
        held[i] = true;
        if (partner[i] >= 0) held[partner[i]] = true;
      }
    }
  }

  // Applies held / tied to `problem`: a held single coordinate is a constant block; a coupling
  // block is constant when both are held, moves on one coordinate (TieManifold) when tied, keeps
  // one coordinate fixed (SubsetManifold) when one is held. Returns false when nothing is free.
  bool apply_active_set(ceres::Problem* problem) {
    const auto& pairs = parameters.coupled_slots();
    bool any_free = false;
    size_t c = 0;  // coupling blocks come in the order of coupled_slots
    for (const RetargetParameters::Block& b : parameters.blocks()) {
      double* block = x.data() + b.offset;
      bool constant = held[b.offset];
      ceres::Manifold* manifold = nullptr;
      if (b.size == 2) {
        TT_CHECK(pairs[c].first == b.offset, "coupling blocks out of order");
        const bool lo_held = held[b.offset], hi_held = held[b.offset + 1];
        constant = lo_held && hi_held;
        if (!constant) {
          if (tied[c]) manifold = &tie;
          else if (lo_held) manifold = hold_lower.get();
          else if (hi_held) manifold = hold_upper.get();
        }
        ++c;
        if (problem->GetManifold(block) != manifold) problem->SetManifold(block, manifold);
      }
      if (constant) {
        problem->SetParameterBlockConstant(block);
      } else {
        problem->SetParameterBlockVariable(block);
        any_free = true;
      }
    }
    return any_free;
  }

  Outcome solve(const Eigen::VectorXd& q_start, bool collision) {
    TT_CHECK(!collision || collision_cost, "collision solve without a collision cost");
    ceres::Problem& problem = collision ? with_collision : goals;
    parameters.x_from_q(q_start, x.data());
    for (size_t c = 0; c < tied.size(); ++c) {
      const auto [lo, hi] = parameters.coupled_slots()[c];
      if (x[lo] > x[hi]) project_coupling(static_cast<int>(c));
    }
    gradient(collision);
    initial_active_set();
    std::fill(blocked_count.begin(), blocked_count.end(), 0);
    Outcome out;
    for (int round = 0; round < options.max_rounds; ++round) {
      const int budget = options.max_iterations - out.iterations;
      if (budget <= 0 || !apply_active_set(&problem)) break;
      solver_options.max_num_iterations = budget;
      ceres::Solve(solver_options, &problem, &summary);
      out.iterations += static_cast<int>(summary.iterations.size()) - 1;  // [0] is the start
      out.rounds += 1;
      gradient(collision);
      if (summary.termination_type == ceres::USER_SUCCESS) {
        add_blocking();  // the callback stopped the round on a new constraint
        continue;
      }
      if (summary.termination_type != ceres::CONVERGENCE) break;  // budget or failure
      const bool added = add_blocking();  // converged onto a bound or a coupling: keep it
      if (!release_by_gradient() && !added) break;  // every multiplier has the right sign
    }
    // Budget spent with a coupling still violated (or violated within the tolerance): project.
    for (size_t c = 0; c < tied.size(); ++c) {
      const auto [lo, hi] = parameters.coupled_slots()[c];
      if (x[lo] > x[hi]) project_coupling(static_cast<int>(c));
    }
    out.q = parameters.q_from_x(x.data());
    out.cost = summary.final_cost;
    return out;
  }

  static constexpr double kBoundTolerance = 1e-10;     // rad; Ceres projects exactly onto bounds
  static constexpr double kCouplingTolerance = 1e-9;   // rad

  RetargetSolverOptions options;
  RetargetParameters parameters;
  RetargetGoalCost goal_cost;
  std::unique_ptr<RetargetCollisionCost> collision_cost;  // null without collision solves
  ceres::Problem goals;           // the goal cost
  ceres::Problem with_collision;  // the goal cost and the collision cost
  std::vector<double> x;          // (num_x): the parameter blocks of both problems, contiguous
  std::vector<double*> blocks;    // the blocks inside x
  std::vector<bool> held;  // (num_x)
  std::vector<bool> tied;  // (couplings)
  std::vector<int> blocked_count;  // (num_x) times a free coordinate was blocked in this solve
  TieManifold tie;  // shared by the coupling blocks (stateless)
  std::unique_ptr<ceres::Manifold> hold_lower, hold_upper;  // (q_lo, q_hi) with q_lo / q_hi fixed
  ceres::Solver::Options solver_options;
  ceres::Solver::Summary summary;
  Eigen::VectorXd g;
  std::vector<double> residuals, jacobian;
  std::vector<double*> block_jacobians;
};

RetargetSolver::RetargetSolver(const RobotModel& model, const HandMapping& mapping,
                               const RetargetReference& reference,
                               const RetargetSolverOptions& options)
    : impl_(std::make_unique<Impl>(model, mapping, reference, options)) {
  TT_CHECK(options.max_iterations >= 1 && options.max_rounds >= 1, "solver budget must be >= 1");
}

RetargetSolver::~RetargetSolver() = default;

void RetargetSolver::set_goals(const RetargetGoals& goals) { impl_->goal_cost.set_goals(goals); }

bool RetargetSolver::has_collision() const { return impl_->collision_cost != nullptr; }

RetargetSolver::Outcome RetargetSolver::solve(const Eigen::VectorXd& q_start, bool collision) {
  return impl_->solve(q_start, collision);
}

const RetargetParameters& RetargetSolver::parameters() const { return impl_->parameters; }

}  // namespace transteleop
