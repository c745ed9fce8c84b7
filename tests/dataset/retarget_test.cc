// Retargeting: analytic Jacobians against Ceres' numeric differentiation, the palm frame and
// rescaling, the round trip (the Shadow's own keypoints as the "human"), rejection counting.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/config_reader.h"
#include "core/error.h"
#include "dataset/hand_mapping.h"
#include "dataset/retarget_cost.h"
#include "dataset/retarget_goals.h"
#include "dataset/retarget_parameters.h"
#include "dataset/retargeter.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"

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

  // Joints uniform within the mapping's limits, J1 <= J2 (the larger of two draws is J2), the
  // fixed joints at their values.
  static Eigen::VectorXd random_q(std::mt19937_64& rng) {
    Eigen::VectorXd q = neutral_q();
    for (int i = 0; i < model_->num_dofs(); ++i)
      q[i] = std::uniform_real_distribution<double>(mapping_->lower_limits[i],
                                                    mapping_->upper_limits[i])(rng);
    for (const FixedJoint& f : mapping_->fixed_joints) q[f.dof] = f.value;
    for (const JointCoupling& c : mapping_->couplings)
      if (q[c.lower_dof] > q[c.upper_dof]) std::swap(q[c.lower_dof], q[c.upper_dof]);
    return q;
  }
  static Eigen::VectorXd neutral_q() { return measure_retarget_reference(*model_, *mapping_).q_neutral; }
  // The smallest capsule gap at q (m).
  static double min_gap(const Eigen::VectorXd& q) {
    LinkPoses T;
    forward_kinematics(*model_, q, &T);
    std::vector<double> gaps;
    capsule_gaps(*model_, *mapping_, T, &gaps);
    return *std::min_element(gaps.begin(), gaps.end());
  }
  // Seeds that are not the answer: the neutral pose and every joint at the middle of its range.
  static std::vector<Eigen::VectorXd> generic_seeds() {
    Eigen::VectorXd mid = neutral_q();
    for (int i = 0; i < model_->num_dofs(); ++i)
      mid[i] = 0.5 * (mapping_->lower_limits[i] + mapping_->upper_limits[i]);
    for (const FixedJoint& f : mapping_->fixed_joints) mid[f.dof] = f.value;
    return {neutral_q(), mid};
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
// max_i |a_i - b_i| (a plain loop: GCC 12 warns falsely on Eigen's AVX-512 reductions).
double max_abs_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double m = 0.0;
  for (int i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

// diag((J^T J + 1e-12 I)^-1) by a plain Cholesky factorization (loops, for the same reason).
std::vector<double> inverse_diagonal_of_normal_matrix(const Eigen::MatrixXd& J) {
  const int n = static_cast<int>(J.cols()), m = static_cast<int>(J.rows());
  std::vector<double> A(n * n, 0.0), L(n * n, 0.0), out(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      for (int r = 0; r < m; ++r) A[i * n + j] += J(r, i) * J(r, j);
      if (i == j) A[i * n + j] += 1e-12;
    }
  for (int j = 0; j < n; ++j) {
    double d = A[j * n + j];
    for (int k = 0; k < j; ++k) d -= L[j * n + k] * L[j * n + k];
    L[j * n + j] = std::sqrt(std::max(d, 1e-300));
    for (int i = j + 1; i < n; ++i) {
      double v = A[i * n + j];
      for (int k = 0; k < j; ++k) v -= L[i * n + k] * L[j * n + k];
      L[i * n + j] = v / L[j * n + j];
    }
  }
  for (int c = 0; c < n; ++c) {  // solve L L^T z = e_c, keep z_c
    std::vector<double> y(n, 0.0), z(n, 0.0);
    for (int i = 0; i < n; ++i) {
      double v = i == c ? 1.0 : 0.0;
      for (int k = 0; k < i; ++k) v -= L[i * n + k] * y[k];
      y[i] = v / L[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {
      double v = y[i];
      for (int k = i + 1; k < n; ++k) v -= L[k * n + i] * z[k];
      z[i] = v / L[i * n + i];
    }
    out[c] = z[c];
  }
  return out;
}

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


TEST_F(RetargetTest, SegmentClosestPointsMatchesBruteForce) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a0(u(rng), u(rng), u(rng)), a1(u(rng), u(rng), u(rng));
    Eigen::Vector3d b0(u(rng), u(rng), u(rng)), b1(u(rng), u(rng), u(rng));
    if (trial % 10 == 0) b1 = b0 + (a1 - a0);  // parallel
    if (trial % 10 == 1) b1 = b0;              // a point
    double s, t;
    const double d = segment_closest_points(a0, a1, b0, b1, &s, &t);
    EXPECT_NEAR(d, ((a0 + s * (a1 - a0)) - (b0 + t * (b1 - b0))).norm(), 1e-12);
    double best = 1e9;
    for (int i = 0; i <= 200; ++i)
      for (int j = 0; j <= 200; ++j)
        best = std::min(best, ((a0 + (i / 200.0) * (a1 - a0)) - (b0 + (j / 200.0) * (b1 - b0))).norm());
    EXPECT_LE(d, best + 1e-12);
    EXPECT_GE(d, best - 0.02);  // the grid's resolution
  }
}

TEST_F(RetargetTest, RobotPalmFrameIsTheShadowPalmFrame) {
  // Shadow palm: x toward the index side, y out of the back of the hand, z toward the fingers.
  const RetargetReference ref = measure_retarget_reference(*model_, *mapping_);
  EXPECT_GT(ref.T_palm_frame.linear().col(0).dot(Eigen::Vector3d::UnitX()), 0.99);
  EXPECT_GT(ref.T_palm_frame.linear().col(2).dot(Eigen::Vector3d::UnitZ()), 0.99);
  // Segment lengths: the Shadow's phalanges (docs/paper_facts.md section 7).
  ASSERT_EQ(ref.segment_lengths_m.size(), 5u);
  EXPECT_NEAR(ref.segment_lengths_m[0][0], 0.038, 1e-9);  // thumb proximal
  EXPECT_NEAR(ref.segment_lengths_m[0][1], 0.032, 1e-9);
  EXPECT_NEAR(ref.segment_lengths_m[0][2], 0.0275, 1e-9);
  for (int f = 1; f < 5; ++f) {
    EXPECT_NEAR(ref.segment_lengths_m[f][0], 0.045, 1e-9) << mapping_->fingers[f].name;
    EXPECT_NEAR(ref.segment_lengths_m[f][1], 0.025, 1e-9);
    EXPECT_NEAR(ref.segment_lengths_m[f][2], 0.026, 1e-9);
  }
}

TEST_F(RetargetTest, GoalsKeepBoneDirectionsWithRobotLengthsInAnyFrame) {
  const RetargetReference ref = measure_retarget_reference(*model_, *mapping_);
  std::mt19937_64 rng(11);
  HumanKeypoints kp = robot_keypoints(random_q(rng));
  // A human twice the size, somewhere else, turned: same goals.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.4, -1.2, 2.0);
  HumanKeypoints moved;
  for (int k = 0; k < kNumBigHandKeypoints; ++k) moved[k] = T * (2.0 * kp[k]);
  const RetargetGoals a = compute_retarget_goals(*mapping_, ref, kp);
  const RetargetGoals b = compute_retarget_goals(*mapping_, ref, moved);
  for (size_t f = 0; f < a.fingers.size(); ++f) {
    for (size_t k = 0; k < a.fingers[f].offsets_palm_m.size(); ++k)
      EXPECT_LT((a.fingers[f].offsets_palm_m[k] - b.fingers[f].offsets_palm_m[k]).norm(), 1e-12);
    // Each rescaled segment has the robot's length.
    for (size_t k = 1; k < a.fingers[f].offsets_palm_m.size(); ++k)
      EXPECT_NEAR((a.fingers[f].offsets_palm_m[k] - a.fingers[f].offsets_palm_m[k - 1]).norm(),
                  ref.segment_lengths_m[f][k - 1], 1e-12);
  }
}

TEST_F(RetargetTest, DegenerateHumanPalmIsRejectedWithTheKeypoints) {
  const RetargetReference ref = measure_retarget_reference(*model_, *mapping_);
  HumanKeypoints kp;
  kp.fill(Eigen::Vector3d::Zero());
  try {
    compute_retarget_goals(*mapping_, ref, kp);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("human palm frame"), std::string::npos) << e.what();
  }
  std::mt19937_64 rng(12);
  kp = robot_keypoints(random_q(rng));
  kp[static_cast<int>(BigHandKeypoint::kIDIP)] = kp[static_cast<int>(BigHandKeypoint::kIPIP)];
  try {
    compute_retarget_goals(*mapping_, ref, kp);
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("IPIP -> IDIP"), std::string::npos) << e.what();
  }
}

// Round trip: the Shadow's own keypoints (FK of sampled joints, in BigHand order, moved to a
// random frame) as the "human". Rescaling the robot's own bones to the robot's own lengths gives
// back its own points, so a good solver recovers the joints and the tips exactly -- except for
// joints the goals do not determine. "Unambiguous" is measured, not assumed: with J the Jacobian
// of the weighted goal residuals at the true joints (column J_i for joint i), joint i is
// unambiguous when its effect on the goals is its own: the variance inflation factor
// [(J^T J)^-1]_ii (J^T J)_ii = 1 / sin^2(angle between J_i and the span of the other columns)
// is at most 100 (at least 10% of its effect is independent of the other joints) and |J_i| >=
// 1 mm/rad. That excludes the singular cases: J4 of a straight finger bent 90 deg at J3 (it only
// rolls the finger about itself), THJ5 of a straight thumb at THJ4 = 0, and the like. Sampled
// poses whose capsules collide are skipped (the collision solve would rightly move them).
TEST_F(RetargetTest, RoundTripRecoversShadowJointsAndTips) {
  Retargeter retargeter(*model_, *mapping_);
  retargeter.set_seeds(generic_seeds());
  const RetargetReference& ref = retargeter.reference();
  const RetargetParameters params(*model_, *mapping_, ref.q_neutral);
  RetargetGoalCost cost(*model_, *mapping_, ref, params);
  std::mt19937_64 rng(21);
  int tested = 0, joints_used = 0, joints_total = 0;
  double sum_abs_error = 0.0, sum_abs_error_all = 0.0, worst_tip_mm = 0.0;
  while (tested < 150) {
    const Eigen::VectorXd q_true = random_q(rng);
    if (min_gap(q_true) < 0.001) continue;
    HumanKeypoints kp = robot_keypoints(q_true);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.1 * tested, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
    for (Eigen::Vector3d& p : kp) p = T * p;
    const RetargetResult r = retargeter.retarget(kp);
    ++tested;
    worst_tip_mm = std::max(worst_tip_mm, r.max_tip_error_mm);
    EXPECT_FALSE(r.rejected);

    // Ambiguity from the goal Jacobian at the truth.
    cost.set_goals(retargeter.last_goals());
    std::vector<double> x(params.num_x());
    params.x_from_q(q_true, x.data());
    const int m = cost.num_residuals(), n = params.num_x();
    std::vector<double> residuals(m), J(static_cast<size_t>(m) * n);
    std::vector<double*> jacobians;
    for (const RetargetParameters::Block& b : params.blocks())
      jacobians.push_back(J.data() + static_cast<size_t>(m) * b.offset);
    const std::vector<double*> blocks = params.block_pointers(x.data());
    cost.Evaluate(blocks.data(), residuals.data(), jacobians.data());
    Eigen::MatrixXd Jx(m, n);
    for (const RetargetParameters::Block& b : params.blocks())
      for (int r2 = 0; r2 < m; ++r2)
        for (int j = 0; j < b.size; ++j)
          Jx(r2, b.offset + j) = J[static_cast<size_t>(m) * b.offset + r2 * b.size + j];
    const std::vector<double> inverse_diagonal = inverse_diagonal_of_normal_matrix(Jx);
    for (int i = 0; i < n; ++i) {
      ++joints_total;
      const double error = std::abs(r.q[params.slot_dofs()[i]] - q_true[params.slot_dofs()[i]]);
      sum_abs_error_all += error;
      double column_sq = 0.0;  // (J^T J)_ii
      for (int r2 = 0; r2 < m; ++r2) column_sq += Jx(r2, i) * Jx(r2, i);
      if (column_sq < 1e-6 || inverse_diagonal[i] * column_sq > 100.0) continue;
      ++joints_used;
      sum_abs_error += error;
    }
  }
  const double mean_error = sum_abs_error / joints_used;
  EXPECT_LT(worst_tip_mm, 2.0);
  EXPECT_LT(mean_error, 0.02);
  // The exclusion must stay the exception, or the test would say little.
  EXPECT_GT(joints_used, 0.8 * joints_total) << joints_used << " of " << joints_total;
  std::printf("round trip: %d poses, worst tip %.4f mm, mean |joint error| %.5f rad over %d of %d "
              "joints (unambiguous), %.5f rad over all\n", tested, worst_tip_mm, mean_error,
              joints_used, joints_total, sum_abs_error_all / joints_total);
}

TEST_F(RetargetTest, ResultCarriesReleaseOrderJointsResidualsAndTipErrors) {
  Retargeter retargeter(*model_, *mapping_);
  std::mt19937_64 rng(31);
  Eigen::VectorXd q = random_q(rng);
  while (min_gap(q) < 0.001) q = random_q(rng);
  const RetargetResult r = retargeter.retarget(robot_keypoints(q));
  ASSERT_EQ(r.joints_rad.size(), 22);
  EXPECT_EQ(r.joints_rad, shadow_release_from_q(*model_, r.q));
  EXPECT_EQ(mapping_->output_joint_names, shadow_release_joint_names());
  EXPECT_EQ(retargeter.goal_names().size(), 16u);  // 10 positions, 6 directions
  EXPECT_EQ(r.goal_errors.size(), 16u);
  EXPECT_EQ(retargeter.goal_names()[0], "thumb.TTIP position");
  ASSERT_EQ(r.tip_errors_mm.size(), 5u);
  EXPECT_EQ(r.max_tip_error_mm, *std::max_element(r.tip_errors_mm.begin(), r.tip_errors_mm.end()));
  // The wrist stays at 0; limits and J1 <= J2 hold exactly.
  EXPECT_EQ(r.q[model_->dof_index("rh_WRJ1")], 0.0);
  EXPECT_EQ(r.q[model_->dof_index("rh_WRJ2")], 0.0);
  for (int i = 0; i < model_->num_dofs(); ++i) {
    EXPECT_GE(r.q[i], mapping_->lower_limits[i]);
    EXPECT_LE(r.q[i], mapping_->upper_limits[i]);
  }
  for (const JointCoupling& c : mapping_->couplings) EXPECT_LE(r.q[c.lower_dof], r.q[c.upper_dof]);
  EXPECT_GT(r.iterations, 0);
}

// A hand whose DIPs want to bend twice as far as their PIPs: J1 <= J2 must bind, J1 = J2.
TEST_F(RetargetTest, CouplingBindsWhenTheDistalJointWantsMore) {
  Retargeter retargeter(*model_, *mapping_);
  Eigen::VectorXd q = neutral_q();
  for (const char* f : {"FF", "MF", "RF", "LF"}) {
    q[model_->dof_index(str("rh_", f, "J3"))] = 0.3;
    q[model_->dof_index(str("rh_", f, "J2"))] = 0.4;
  }
  // Bend the robot's own distal phalanges to 0.9 on a copy of the model's limits: the "human".
  HumanKeypoints kp = robot_keypoints(q);
  LinkPoses T;
  Eigen::VectorXd q_bent = q;
  for (const char* f : {"FF", "MF", "RF", "LF"}) q_bent[model_->dof_index(str("rh_", f, "J1"))] = 0.9;
  forward_kinematics(*model_, q_bent, &T);
  for (int k = 0; k < kNumBigHandKeypoints; ++k)
    kp[k] = T[mapping_->keypoints[k].link] * mapping_->keypoints[k].point_link;
  const RetargetResult r = retargeter.retarget(kp);
  for (const JointCoupling& c : mapping_->couplings) {
    EXPECT_LE(r.q[c.lower_dof], r.q[c.upper_dof]);
    EXPECT_NEAR(r.q[c.lower_dof], r.q[c.upper_dof], 1e-9) << model_->dof_joint(c.lower_dof).name;
    EXPECT_GT(r.q[c.upper_dof], 0.4);  // J2 takes up part of the missing bend
  }
}

// Reachable poses (the robot's own) are kept, a hyperextended index finger (the robot's J3 starts
// at 0) is rejected, and the counts add up.
TEST_F(RetargetTest, RejectsAndCountsUnreachablePoses) {
  Retargeter retargeter(*model_, *mapping_);
  retargeter.set_seeds(generic_seeds());
  std::mt19937_64 rng(41);
  int reachable = 0, bent_back = 0;
  for (int i = 0; reachable < 12 || bent_back < 6; ++i) {
    Eigen::VectorXd q = random_q(rng);
    if (min_gap(q) < 0.001) continue;
    HumanKeypoints kp = robot_keypoints(q);
    const bool bend_back = i % 2 == 0;
    if (bend_back) {
      // Turn the index PIP, DIP and tip about the MCP's flexion axis to FFJ3 = -1 rad.
      LinkPoses T;
      forward_kinematics(*model_, q, &T);
      const Eigen::Isometry3d& T_prox = T[model_->link_index("rh_ffproximal")];
      const Eigen::Vector3d axis = T_prox.linear().col(0);
      const Eigen::Vector3d o = T_prox.translation();
      const double angle = -(q[model_->dof_index("rh_FFJ3")] + 1.0);
      const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
      for (BigHandKeypoint k : {BigHandKeypoint::kIPIP, BigHandKeypoint::kIDIP, BigHandKeypoint::kITIP})
        kp[static_cast<int>(k)] = o + R * (kp[static_cast<int>(k)] - o);
    }
    const RetargetResult r = retargeter.retarget(kp);
    EXPECT_EQ(r.rejected, bend_back) << "pose " << i << ": max tip error " << r.max_tip_error_mm;
    EXPECT_EQ(r.rejected, r.max_tip_error_mm > retargeter.options().reject_tip_error_mm);
    (bend_back ? bent_back : reachable) += 1;
  }
  EXPECT_EQ(retargeter.stats().pairs, reachable + bent_back);
  EXPECT_EQ(retargeter.stats().rejected, bent_back);

  // The threshold is the option's.
  RetargetOptions lenient;
  lenient.reject_tip_error_mm = 1000.0;
  Retargeter accept_all(*model_, *mapping_, lenient);
  std::mt19937_64 rng2(41);
  HumanKeypoints kp = robot_keypoints(random_q(rng2));
  std::swap(kp[static_cast<int>(BigHandKeypoint::kITIP)], kp[static_cast<int>(BigHandKeypoint::kMTIP)]);
  EXPECT_FALSE(accept_all.retarget(kp).rejected);
}

// Determinism with the nearest-seed warm start: a result does not depend on what came before.
TEST_F(RetargetTest, NearestSeedResultsDoNotDependOnHistory) {
  std::mt19937_64 rng(51);
  const HumanKeypoints a = robot_keypoints(random_q(rng));
  const HumanKeypoints b = robot_keypoints(random_q(rng));
  Retargeter first(*model_, *mapping_);
  first.set_seeds(generic_seeds());
  first.retarget(a);
  const RetargetResult after_a = first.retarget(b);
  Retargeter fresh(*model_, *mapping_);
  fresh.set_seeds(generic_seeds());
  const RetargetResult alone = fresh.retarget(b);
  EXPECT_EQ(after_a.q, alone.q);  // bit for bit
  EXPECT_EQ(after_a.cost, alone.cost);
}

TEST_F(RetargetTest, LeftHandInputIsMirrored) {
  HandMapping left = *mapping_;
  left.human_side = HandSide::kLeft;
  std::mt19937_64 rng(61);
  Eigen::VectorXd q = random_q(rng);
  while (min_gap(q) < 0.001) q = random_q(rng);
  HumanKeypoints kp = robot_keypoints(q);
  HumanKeypoints mirrored = kp;
  for (Eigen::Vector3d& p : mirrored) p.y() = -p.y();  // any mirror plane makes a left hand
  Retargeter right_rt(*model_, *mapping_), left_rt(*model_, left);
  const RetargetResult r = right_rt.retarget(kp), l = left_rt.retarget(mirrored);
  EXPECT_LT(max_abs_diff(r.q, l.q), 1e-6);
}

// Fingers crossing into each other: the first solution (collision off) penetrates, the collision
// solve pushes the capsules apart.
TEST_F(RetargetTest, CollisionPenaltyPushesCapsulesApart) {
  Eigen::VectorXd q = neutral_q();
  q[model_->dof_index("rh_FFJ4")] = -0.349;  // index toward the middle finger
  q[model_->dof_index("rh_MFJ4")] = 0.349;   // middle toward the index finger
  for (const char* j : {"rh_FFJ3", "rh_MFJ3"}) q[model_->dof_index(j)] = 0.2;
  ASSERT_LT(min_gap(q), -0.002);
  HandMapping no_collision = *mapping_;
  no_collision.collision.mode = CollisionMode::kOff;
  Retargeter plain(*model_, no_collision), careful(*model_, *mapping_);
  const RetargetResult a = plain.retarget(robot_keypoints(q));
  const RetargetResult b = careful.retarget(robot_keypoints(q));
  EXPECT_FALSE(a.collision_solve);
  EXPECT_LT(a.min_capsule_gap_m, -0.002);
  EXPECT_TRUE(b.collision_solve);
  EXPECT_GT(b.min_capsule_gap_m, a.min_capsule_gap_m + 0.001);
  EXPECT_GT(b.max_tip_error_mm, a.max_tip_error_mm);  // the price: the tips move off their goals
  EXPECT_EQ(careful.stats().collision_solves, 1);
}

TEST_F(RetargetTest, PreviousWarmStartStartsFromTheLastSolution) {
  RetargetOptions options;
  options.warm_start = WarmStart::kPrevious;
  Retargeter retargeter(*model_, *mapping_, options);
  std::mt19937_64 rng(81);
  Eigen::VectorXd q = random_q(rng);
  while (min_gap(q) < 0.001) q = random_q(rng);
  const RetargetResult first = retargeter.retarget(robot_keypoints(q));
  EXPECT_GE(first.seed_index, 0);  // nothing before: the nearest seed
  // The same hand again: the start is the answer, so the solve ends at once.
  const RetargetResult again = retargeter.retarget(robot_keypoints(q));
  EXPECT_EQ(again.seed_index, -1);
  EXPECT_LE(again.iterations, 2);
  EXPECT_LT(again.max_tip_error_mm, 1e-3);
  retargeter.reset_previous();
  EXPECT_GE(retargeter.retarget(robot_keypoints(q)).seed_index, 0);
}

TEST_F(RetargetTest, OptionsAreReadStrictly) {
  const RetargetOptions o = read_retarget_options(ConfigReader::parse(
      "warm_start: previous\nmax_iterations: 12\nreject_tip_error_mm: 20\nlinear_solver: dense_qr\n",
      "test.yaml"));
  EXPECT_EQ(o.warm_start, WarmStart::kPrevious);
  EXPECT_EQ(o.max_iterations, 12);
  EXPECT_EQ(o.reject_tip_error_mm, 20.0);
  EXPECT_TRUE(o.dense_qr);
  EXPECT_EQ(o.max_rounds, RetargetOptions{}.max_rounds);
  auto error_of = [](const std::string& text) -> std::string {
    try {
      read_retarget_options(ConfigReader::parse(text, "test.yaml"));
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("reject_tip_error: 10").find("did you mean 'reject_tip_error_mm'"),
            std::string::npos);
  EXPECT_NE(error_of("warm_start: nearest").find("nearest_seed"), std::string::npos);
  EXPECT_NE(error_of("max_iterations: 0").find("max_iterations"), std::string::npos);
  EXPECT_NE(error_of("reject_tip_error_mm: -1").find("reject_tip_error_mm"), std::string::npos);
}

// Retargeting works for any URDF hand with a mapping: a two-finger hand made here.
TEST(RetargetGenericHandTest, TwoFingerHandRoundTrip) {
  auto finger = [](const std::string& f, double x) {
    std::string s;
    s += "<link name='" + f + "_base'/><link name='" + f + "_prox'/><link name='" + f +
         "_mid'/><link name='" + f + "_tip'/>";
    s += "<joint name='" + f + "_abd' type='revolute'><parent link='palm'/><child link='" + f +
         "_base'/><origin xyz='" + std::to_string(x) +
         " 0 0.09'/><axis xyz='0 1 0'/><limit lower='-0.3' upper='0.3' effort='1' velocity='1'/></joint>";
    s += "<joint name='" + f + "_mcp' type='revolute'><parent link='" + f + "_base'/><child link='" + f +
         "_prox'/><axis xyz='1 0 0'/><limit lower='0' upper='1.5' effort='1' velocity='1'/></joint>";
    s += "<joint name='" + f + "_pip' type='revolute'><parent link='" + f + "_prox'/><child link='" + f +
         "_mid'/><origin xyz='0 0 0.05'/><axis xyz='1 0 0'/><limit lower='0' upper='1.5' effort='1' velocity='1'/></joint>";
    s += "<joint name='" + f + "_tipj' type='fixed'><parent link='" + f + "_mid'/><child link='" + f +
         "_tip'/><origin xyz='0 0 0.04'/></joint>";
    return s;
  };
  const std::string urdf = "<robot name='pincer'><link name='base'/><link name='palm'/>"
                           "<joint name='palm_fixed' type='fixed'><parent link='base'/><child link='palm'/>"
                           "<origin xyz='0 0 0.03'/></joint>" + finger("a", 0.02) + finger("b", -0.02) + "</robot>";
  const RobotModel model = load_urdf_string(urdf, ".", "test:pincer");
  const std::string yaml = R"(
palm_link: palm
keypoints: {Wrist: base, IMCP: a_prox, IPIP: a_mid, ITIP: a_tip, MMCP: b_prox, MPIP: b_mid, MTIP: b_tip}
palm_frame: {wrist: Wrist, forward: [IMCP, MMCP], radial: [MMCP, IMCP]}
fingers:
  a:
    chain: [IMCP, IPIP, ITIP]
    position_goals: {ITIP: 1.0, IPIP: 0.2}
    direction_goals: {a_prox: {axis: [0, 0, 1], from: IMCP, to: IPIP}}
  b:
    chain: [MMCP, MPIP, MTIP]
    position_goals: {MTIP: 1.0}
output_joints: [a_abd, a_mcp, a_pip, b_abd, b_mcp, b_pip]
)";
  const HandMapping mapping = parse_hand_mapping(yaml, "test:pincer.yaml", model);
  Retargeter retargeter(model, mapping);
  std::mt19937_64 rng(71);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(model.num_dofs());
    for (int i = 0; i < q.size(); ++i)
      q[i] = std::uniform_real_distribution<double>(model.lower_limits()[i] + 0.1,
                                                    model.upper_limits()[i] - 0.1)(rng);
    LinkPoses T;
    forward_kinematics(model, q, &T);
    HumanKeypoints kp;
    kp.fill(Eigen::Vector3d(1, 2, 3));  // unmapped keypoints are never read
    for (int k = 0; k < kNumBigHandKeypoints; ++k)
      if (mapping.keypoints[k].link >= 0) kp[k] = T[mapping.keypoints[k].link] * mapping.keypoints[k].point_link;
    const RetargetResult r = retargeter.retarget(kp);
    EXPECT_LT(r.max_tip_error_mm, 0.01);
    ASSERT_EQ(r.joints_rad.size(), 6);
    // Finger b has no direction goal, but tip and its planar chain fix both joints, and the
    // abduction follows from the tip's side.
    EXPECT_LT(max_abs_diff(r.q, q), 1e-3) << "trial " << trial;
  }
}

}  // namespace
}  // namespace transteleop
