// Retargeting: analytic Jacobians against Ceres' numeric differentiation, the palm frame and
// rescaling, the round trip (the Shadow's own keypoints as the "human"), rejection counting.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "dataset/hand_mapping.h"
#include "dataset/retarget_cost.h"
#include "dataset/retarget_goals.h"
#include "dataset/retarget_parameters.h"
#include "dataset/retargeter.h"
#include "render/error.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"

namespace transteleop {
namespace {

class RetargetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new RobotModel(load_robot_model("builtin:shadow_e_right"));
    mapping_ = new HandMapping(load_hand_mapping(shadow_mapping_path(TT_SOURCE_DIR), *model_));
  }
  static void TearDownTestSuite() {
    delete mapping_;
    delete model_;
  }

  // Uniform x strictly inside the bounds (away from them by `margin` of the range).
  static std::vector<double> random_x(const RetargetParameters& p, std::mt19937_64& rng,
                                      double margin = 0.05) {
    std::vector<double> x(p.num_x());
    for (int i = 0; i < p.num_x(); ++i) {
      const double lo = p.lower_x()[i], hi = p.upper_x()[i], r = hi - lo;
      x[i] = std::uniform_real_distribution<double>(lo + margin * r, hi - margin * r)(rng);
    }
    return x;
  }
  // The robot's own mapped keypoints at q, in the root frame: a "human" the robot can match.
  static HumanKeypoints robot_keypoints(const Eigen::VectorXd& q) {
    LinkPoses T;
    forward_kinematics(*model_, q, &T);
    HumanKeypoints kp;
    for (int k = 0; k < kNumBigHandKeypoints; ++k) {
      const RobotPoint& p = mapping_->keypoints[k];
      kp[k] = T[p.link] * p.point_link;
    }
    return kp;
  }

  static RobotModel* model_;
  static HandMapping* mapping_;
};
RobotModel* RetargetTest::model_ = nullptr;
HandMapping* RetargetTest::mapping_ = nullptr;

// A cost whose Jacobian entry (row, col) is off by `delta`: the gradient check must catch it.
class CorruptedCost : public ceres::CostFunction {
 public:
  CorruptedCost(const ceres::CostFunction& inner, int row, int col, double delta)
      : inner_(inner), row_(row), col_(col), delta_(delta) {
    set_num_residuals(inner.num_residuals());
    *mutable_parameter_block_sizes() = inner.parameter_block_sizes();
  }
  // (row, col): a residual row and a parameter block of size 1.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    if (!inner_.Evaluate(parameters, residuals, jacobians)) return false;
    if (jacobians && jacobians[col_]) jacobians[col_][row_] += delta_;
    return true;
  }

 private:
  const ceres::CostFunction& inner_;
  int row_, col_;
  double delta_;
};

// The worst entry of |J - J_fd| / max(1e-3 max|J|, |J|) against central differences: for the
// failure message (Ceres' ProbeResults cannot be used here: its Eigen matrices are allocated
// inside libceres, built without -march=native, and freed by code built with it).
std::string worst_entry(const ceres::CostFunction& cost, const RetargetParameters& params,
                        const std::vector<double>& x) {
  const int m = cost.num_residuals(), n = static_cast<int>(x.size());
  std::vector<double> r(m), rp(m), rm(m), J(static_cast<size_t>(m) * n);
  std::vector<double> xc = x;
  const std::vector<double*> blocks = params.block_pointers(xc.data());
  std::vector<double*> jacobians;
  for (const RetargetParameters::Block& b : params.blocks())
    jacobians.push_back(J.data() + static_cast<size_t>(m) * b.offset);  // (m, size) each
  cost.Evaluate(blocks.data(), r.data(), jacobians.data());
  auto entry = [&](int row, int slot) {
    for (const RetargetParameters::Block& b : params.blocks())
      if (slot < b.offset + b.size) return J[static_cast<size_t>(m) * b.offset + row * b.size + (slot - b.offset)];
    return 0.0;
  };
  double max_abs = 0.0;
  for (double v : J) max_abs = std::max(max_abs, std::abs(v));
  double worst = 0.0;
  int wr = 0, wc = 0;
  for (int c = 0; c < n; ++c) {
    const double h = 1e-6;
    xc[c] = x[c] + h;
    cost.Evaluate(blocks.data(), rp.data(), nullptr);
    xc[c] = x[c] - h;
    cost.Evaluate(blocks.data(), rm.data(), nullptr);
    xc[c] = x[c];
    for (int i = 0; i < m; ++i) {
      const double fd = (rp[i] - rm[i]) / (2 * h), a = entry(i, c);
      const double rel = std::abs(a - fd) / std::max(1e-3 * max_abs, std::abs(a));
      if (rel > worst) worst = rel, wr = i, wc = c;
    }
  }
  return str("worst relative error ", worst, " at residual ", wr, ", slot ", wc);
}

// ceres::GradientChecker's verdict: every Jacobian entry within relative precision 1e-5 of its
// numeric estimate (Ridders' extrapolation; its first step, 1e-4 of |x|, stays clear of the kinks
// of max(0, .) that the collision test keeps its configurations away from).
bool gradient_check(const ceres::CostFunction& cost, const RetargetParameters& params,
                    const std::vector<double>& x, std::string* log) {
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  const std::vector<const ceres::Manifold*>* euclidean = nullptr;  // no manifolds
  ceres::GradientChecker checker(&cost, euclidean, options);
  std::vector<double> xc = x;
  const std::vector<double*> blocks = params.block_pointers(xc.data());
  const bool ok = checker.Probe(blocks.data(), 1e-5, nullptr);
  *log = worst_entry(cost, params, x);
  return ok;
}

TEST_F(RetargetTest, GoalCostJacobiansMatchNumericDifferentiation) {
  const RetargetReference ref = measure_retarget_reference(*model_, *mapping_);
  const RetargetParameters params(*model_, *mapping_, ref.q_neutral);
  std::mt19937_64 rng(7);
  for (RetargetGoalTerms terms : {RetargetGoalTerms{true, false}, RetargetGoalTerms{false, true},
                                  RetargetGoalTerms{true, true}}) {
    RetargetGoalCost cost(*model_, *mapping_, ref, params, terms);
    for (int trial = 0; trial < 10; ++trial) {
      // Goals from another random pose, so the residuals are far from zero.
      cost.set_goals(compute_retarget_goals(
          *mapping_, ref, robot_keypoints(params.q_from_x(random_x(params, rng).data()))));
      const std::vector<double> x = random_x(params, rng);
      std::string log;
      EXPECT_TRUE(gradient_check(cost, params, x, &log))
          << "positions " << terms.positions << " directions " << terms.directions << "\n" << log;
    }
  }
}

TEST_F(RetargetTest, GradientCheckCatchesAWrongJacobianEntry) {
  const RetargetReference ref = measure_retarget_reference(*model_, *mapping_);
  const RetargetParameters params(*model_, *mapping_, ref.q_neutral);
  RetargetGoalCost cost(*model_, *mapping_, ref, params);
  std::mt19937_64 rng(8);
  const std::vector<double> x = random_x(params, rng);
  std::string log;
  ASSERT_TRUE(gradient_check(cost, params, x, &log)) << log;
  // A tip row (index.ITIP y) against FFJ3's block (size 1): an error of 1% of a typical entry.
  const int slot = params.slot_of_dof(model_->dof_index("rh_FFJ3"));
  int block = 0;
  while (params.blocks()[block].offset != slot) ++block;
  ASSERT_EQ(params.blocks()[block].size, 1);
  CorruptedCost corrupted(cost, 7, block, 1e-3);
  EXPECT_FALSE(gradient_check(corrupted, params, x, &log));
}

TEST_F(RetargetTest, CollisionCostJacobiansMatchNumericDifferentiation) {
  const RetargetReference ref = measure_retarget_reference(*model_, *mapping_);
  const RetargetParameters params(*model_, *mapping_, ref.q_neutral);
  RetargetCollisionCost cost(*model_, *mapping_, params);
  std::mt19937_64 rng(9);
  int checked = 0;
  std::vector<double> gaps;
  LinkPoses T;
  for (int trial = 0; trial < 2000 && checked < 10; ++trial) {
    const std::vector<double> x = random_x(params, rng);
    forward_kinematics(*model_, params.q_from_x(x.data()), &T);
    capsule_gaps(*model_, *mapping_, T, &gaps);
    // Only configurations with a penetrating pair, and every pair clear of the kinks by 0.2 mm:
    // max(0, margin - gap) at gap = margin, and |c_a - c_b| where the two axes cross (numeric
    // differences straddling a kink match neither side).
    bool active = false, near_kink = false;
    for (size_t i = 0; i < gaps.size(); ++i) {
      const auto [a, b] = mapping_->collision.pairs[i];
      const double axis_distance = gaps[i] + mapping_->collision.capsules[a].radius_m +
                                   mapping_->collision.capsules[b].radius_m;
      active |= gaps[i] < 0.0;
      near_kink |= std::abs(gaps[i] - mapping_->collision.margin_m) < 2e-4 || axis_distance < 2e-4;
    }
    if (!active || near_kink) continue;
    std::string log;
    EXPECT_TRUE(gradient_check(cost, params, x, &log)) << log;
    ++checked;
  }
  EXPECT_EQ(checked, 10) << "too few colliding configurations found";
}

}  // namespace
}  // namespace transteleop
