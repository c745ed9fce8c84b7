#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "tests/eval/eval_test_support.h"

namespace transteleop {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
// The angles are stored as float: an error of 0.155 rad is that up to a float's rounding.
constexpr double kFloatTol = 1e-6;

// Adds `offset` to one joint's prediction in every frame; returns the last frame's error as float
// arithmetic leaves it (within kFloatTol of the offset in every frame).
double offset_joint(SplitPredictions* p, const std::string& joint, float offset) {
  const int j = joint_index_of(joint);
  double error = 0;
  for (int64_t i = 0; i < p->frames; ++i) {
    float& v = p->predicted[size_t(i * kTestJoints + j)];
    v += offset;
    error = std::abs(double(v) - double(p->truth[size_t(i * kTestJoints + j)]));
  }
  return error;
}

const Metric& metric(const RunMetrics& r, const std::string& name) {
  const Metric* m = r.find(name);
  EXPECT_NE(m, nullptr) << name;
  static const Metric none;
  return m ? *m : none;
}

// A curve that steps from 0 to 1 between the grid thresholds around `step`.
void expect_step(const Curve& c, double step) {
  ASSERT_EQ(c.threshold.size(), c.fraction.size());
  for (size_t p = 0; p < c.threshold.size(); ++p)
    EXPECT_EQ(c.fraction[p], c.threshold[p] > step ? 1.0 : 0.0)
        << c.name << " at " << c.threshold[p];
}

// 0.155 rad on FFJ3 in every frame: both joint curves step there, the per-joint MAE is the
// offset on FFJ3 and 0 on every other joint, the overall MAE is offset / 17 and offset / 22.
TEST(MetricsTest, OffsetOnOneJoint) {
  SplitPredictions p = exact_predictions(40);
  const double e = offset_joint(&p, "FFJ3", 0.155f);
  ASSERT_NEAR(e, 0.155, 1e-6);
  const RunMetrics r = compute_metrics(p);
  EXPECT_EQ(r.frames, 40);
  ASSERT_EQ(r.max_joint_17.threshold.size(), 41u);
  EXPECT_NEAR(r.max_joint_17.threshold[1], 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(r.max_joint_17.threshold.back(), 0.4);
  expect_step(r.max_joint_17, e);
  expect_step(r.max_joint_22, e);
  for (int j = 0; j < kTestJoints; ++j) {
    const double expected = r.joint_names[size_t(j)] == "FFJ3" ? e : 0.0;
    EXPECT_NEAR(r.joint_mae_rad[size_t(j)].value, expected, kFloatTol) << r.joint_names[size_t(j)];
    EXPECT_NEAR(r.joint_mae_deg[size_t(j)].value, expected * kDeg, kFloatTol * kDeg);
  }
  EXPECT_EQ(r.joint_mae_rad[1].name, "mae_rad_FFJ3");
  EXPECT_NEAR(metric(r, "mean_abs_joint_error_17_rad").value, e / 17, kFloatTol);
  EXPECT_NEAR(metric(r, "mean_abs_joint_error_22_rad").value, e / 22, kFloatTol);
  EXPECT_NEAR(metric(r, "mean_abs_joint_error_17_deg").value, e / 17 * kDeg, kFloatTol * kDeg);
  EXPECT_EQ(metric(r, "frac_max_joint_17_below_0_1_rad").value, 0.0);
  EXPECT_EQ(metric(r, "frac_max_joint_17_below_0_2_rad").value, 1.0);
  EXPECT_EQ(metric(r, "frac_max_joint_22_below_0_3_rad").value, 1.0);
  EXPECT_NEAR(r.max_joint_17.auc.value, 1 - e / 0.4, kFloatTol);
  EXPECT_EQ(r.max_joint_17.auc.name, "auc_max_joint_17");
  // Every frame has the same joint errors: every joint metric's interval is the point itself.
  // (The keypoint errors of a J3 offset depend on J2 and J1, which vary with the frame.)
  for (const Metric& m : r.metrics) {
    if (m.name.find("keypoint") != std::string::npos) continue;
    EXPECT_NEAR(m.lo, m.value, kFloatTol) << m.name;
    EXPECT_NEAR(m.hi, m.value, kFloatTol) << m.name;
  }
}

// J1 is not one of the paper's 17 joints: an offset on it leaves the 17-joint curve and MAE at a
// perfect score and moves only the 22-joint ones.
TEST(MetricsTest, OffsetOnJ1LeavesThe17JointCurveAlone) {
  for (const std::string joint : {"FFJ1", "LFJ1", "MFJ1", "RFJ1", "THJ1"}) {
    SplitPredictions p = exact_predictions(10);
    const double e = offset_joint(&p, joint, 0.255f);
    const RunMetrics r = compute_metrics(p);
    expect_step(r.max_joint_17, 0.0);
    expect_step(r.max_joint_22, e);
    EXPECT_EQ(r.max_joint_17.auc.value, 1.0) << joint;
    EXPECT_NEAR(r.max_joint_22.auc.value, 1 - e / 0.4, kFloatTol) << joint;
    EXPECT_EQ(metric(r, "mean_abs_joint_error_17_rad").value, 0.0) << joint;
    EXPECT_NEAR(metric(r, "mean_abs_joint_error_22_rad").value, e / 22, kFloatTol) << joint;
  }
  EXPECT_EQ(paper_joint_indices().size(), 17u);
}

// A known keypoint displacement: FFJ1 bent by theta with the finger otherwise straight moves the
// fingertip (26 mm beyond the J1 axis) by the chord 2 L sin(theta / 2), L sin(theta) along the
// finger's y axis; no other keypoint moves.
TEST(MetricsTest, KeypointCurvesStepAtTheFingertipChord) {
  SplitPredictions p = exact_predictions(12, /*straight=*/true);
  offset_joint(&p, "FFJ1", 0.155f);
  const double theta = double(0.155f), L_mm = 26.0;
  const double chord_mm = 2 * L_mm * std::sin(theta / 2), axis_mm = L_mm * std::sin(theta);
  const RunMetrics r = compute_metrics(p);
  ASSERT_EQ(r.max_keypoint_euclidean.threshold.size(), 41u);
  EXPECT_DOUBLE_EQ(r.max_keypoint_euclidean.threshold.back(), 20.0);
  expect_step(r.max_keypoint_euclidean, chord_mm);
  expect_step(r.max_keypoint_axis, axis_mm);
  EXPECT_NEAR(metric(r, "mean_keypoint_error_mm").value, chord_mm / 16, 1e-9);
  EXPECT_NEAR(r.max_keypoint_euclidean.auc.value, 1 - chord_mm / 20, 1e-9);
  EXPECT_NEAR(r.max_keypoint_axis.auc.value, 1 - axis_mm / 20, 1e-9);
}

// The area of a step curve: half the frames at error a, half at b, one beyond the range (area 0).
TEST(MetricsTest, AreaUnderStepCurves) {
  SplitPredictions p = exact_predictions(5);
  const int j = joint_index_of("MFJ3");
  const float offsets[] = {0.1f, 0.1f, 0.3f, 0.3f, 0.5f};
  for (int i = 0; i < 5; ++i)
    p.predicted[size_t(i * kTestJoints + j)] = p.truth[size_t(i * kTestJoints + j)] + offsets[i];
  double expected = 0;
  for (int i = 0; i < 5; ++i) {
    const double e = std::abs(double(p.predicted[size_t(i * kTestJoints + j)]) -
                              p.truth[size_t(i * kTestJoints + j)]);
    expected += std::max(0.0, 1 - e / 0.4) / 5;
  }
  EXPECT_NEAR(expected, (0.75 + 0.75 + 0.25 + 0.25 + 0) / 5, 1e-6);
  const RunMetrics r = compute_metrics(p);
  EXPECT_NEAR(r.max_joint_17.auc.value, expected, 1e-12);
  EXPECT_NEAR(metric(r, "frac_max_joint_17_below_0_2_rad").value, 0.4, 1e-12);
  // The curve: 0 up to 0.1, 0.4 up to 0.3, 0.8 beyond; never 1 (one frame is beyond the range).
  for (size_t q = 0; q < r.max_joint_17.threshold.size(); ++q) {
    const double t = r.max_joint_17.threshold[q];
    const double f = t <= 0.1 + 1e-6 ? 0.0 : t <= 0.3 + 1e-6 ? 0.4 : 0.8;
    if (std::abs(t - 0.1) > 1e-6 && std::abs(t - 0.3) > 1e-6) {
      EXPECT_NEAR(r.max_joint_17.fraction[q], f, 1e-12) << t;
    }
  }
}

// Frames with different errors: each interval contains its value and is not a point; the
// intervals come out the same on a second run; with 16x the frames they are narrower.
TEST(MetricsTest, IntervalsContainTheValueAreDeterministicAndShrink) {
  auto varied = [](int frames) {
    SplitPredictions p = exact_predictions(frames);
    for (int64_t i = 0; i < frames; ++i)
      for (int j = 0; j < kTestJoints; ++j)
        p.predicted[size_t(i * kTestJoints + j)] += 0.01f * float((i * 5 + j * 7) % 13) - 0.06f;
    return p;
  };
  const SplitPredictions small = varied(60), large = varied(960);
  const RunMetrics a = compute_metrics(small), again = compute_metrics(small),
                   b = compute_metrics(large);
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  int shrunk = 0;
  for (size_t m = 0; m < a.metrics.size(); ++m) {
    const Metric& x = a.metrics[m];
    EXPECT_LE(x.lo, x.value) << x.name;
    EXPECT_GE(x.hi, x.value) << x.name;
    EXPECT_EQ(x.lo, again.metrics[m].lo) << x.name;
    EXPECT_EQ(x.hi, again.metrics[m].hi) << x.name;
    if (b.metrics[m].hi - b.metrics[m].lo < x.hi - x.lo) ++shrunk;
  }
  const Metric& mae = metric(a, "mean_abs_joint_error_22_rad");
  EXPECT_LT(mae.lo, mae.value);
  EXPECT_GT(mae.hi, mae.value);
  const Metric& mae_large = metric(b, "mean_abs_joint_error_22_rad");
  EXPECT_LT(mae_large.hi - mae_large.lo, 0.5 * (mae.hi - mae.lo));
  EXPECT_GT(shrunk, int(a.metrics.size()) / 2);
  for (size_t q = 0; q < a.max_joint_22.fraction.size(); ++q) {
    EXPECT_LE(a.max_joint_22.fraction_lo[q], a.max_joint_22.fraction[q]);
    EXPECT_GE(a.max_joint_22.fraction_hi[q], a.max_joint_22.fraction[q]);
  }
}

// Two runs on the same frames, the second worse by exactly 0.05 rad on FFJ2 in every frame: the
// paired interval of the difference is that constant, although each run's own interval is wide.
TEST(MetricsTest, PairedDifferenceOfAConstantShiftIsExact) {
  SplitPredictions a = exact_predictions(80);
  const int j = joint_index_of("FFJ2");
  for (int64_t i = 0; i < a.frames; ++i)
    a.predicted[size_t(i * kTestJoints + j)] += 0.02f * float(i % 7);
  FrameErrors ea = compute_frame_errors(a);
  FrameErrors eb = ea;
  for (int64_t i = 0; i < eb.frames; ++i)
    eb.abs_joint_error_rad[size_t(i * kTestJoints + j)] += 0.05;
  recompute_max_joint_errors(&eb);
  const Metric d = paired_difference(eb, ea, "mae_rad_FFJ2");
  EXPECT_NEAR(d.value, 0.05, 1e-12);
  EXPECT_NEAR(d.lo, 0.05, 1e-12);
  EXPECT_NEAR(d.hi, 0.05, 1e-12);
  EXPECT_EQ(d.unit, "rad");
  const RunMetrics ra = summarize_metrics(ea);
  EXPECT_GT(metric(ra, "mae_rad_FFJ2").hi - metric(ra, "mae_rad_FFJ2").lo, 0.01);
  FrameErrors shorter = ea;
  shorter.frames = 79;
  shorter.abs_joint_error_rad.resize(79 * kTestJoints);
  for (auto* v : {&shorter.max_keypoint_axis_error_mm, &shorter.max_keypoint_error_mm,
                  &shorter.mean_keypoint_error_mm})
    v->resize(79);
  recompute_max_joint_errors(&shorter);
  EXPECT_THROW(paired_difference(ea, shorter, "mae_rad_FFJ2"), Error);
  EXPECT_THROW(paired_difference(ea, eb, "no_such_metric"), Error);
}

TEST(MetricsTest, ImageErrorIsTheMeanAndAbsentWithoutADecoder) {
  SplitPredictions p = exact_predictions(4);
  EXPECT_EQ(compute_metrics(p).find("image_error_mm"), nullptr);
  p.image_error_mm = {1.0, 2.0, 3.0, 6.0};
  const RunMetrics r = compute_metrics(p);
  const Metric& m = metric(r, "image_error_mm");
  EXPECT_DOUBLE_EQ(m.value, 3.0);
  EXPECT_EQ(m.unit, "mm");
  EXPECT_GE(m.lo, 1.0);
  EXPECT_LE(m.hi, 6.0);
  EXPECT_LT(m.lo, 3.0);
  EXPECT_GT(m.hi, 3.0);
}

TEST(MetricsTest, StableNames) {
  const RunMetrics r = compute_metrics(exact_predictions(3));
  const std::vector<std::string> expected_first = {"mean_abs_joint_error_17_rad",
                                                   "mean_abs_joint_error_22_rad",
                                                   "mean_abs_joint_error_17_deg",
                                                   "mean_abs_joint_error_22_deg",
                                                   "auc_max_joint_17",
                                                   "auc_max_joint_22",
                                                   "auc_max_keypoint_axis",
                                                   "auc_max_keypoint_euclidean",
                                                   "frac_max_joint_17_below_0_1_rad"};
  for (size_t m = 0; m < expected_first.size(); ++m)
    EXPECT_EQ(r.metrics[m].name, expected_first[m]);
  EXPECT_EQ(r.metrics.size(), 8u + 6u + 1u + 44u);
  EXPECT_NE(r.find("mae_deg_THJ5"), nullptr);
  EXPECT_NE(r.find("frac_max_joint_22_below_0_3_rad"), nullptr);
  EXPECT_EQ(r.joint_names.front(), "FFJ4");
  EXPECT_FALSE(r.paper_joint[size_t(joint_index_of("THJ1"))]);
  EXPECT_TRUE(r.paper_joint[size_t(joint_index_of("THJ5"))]);
}

// Each malformed field is named in the Error.
TEST(MetricsTest, MalformedPredictionsNameTheField) {
  auto expect_error = [](const SplitPredictions& p, const std::string& field) {
    try {
      compute_metrics(p);
      ADD_FAILURE() << "no Error for " << field;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
    }
  };
  SplitPredictions p = exact_predictions(3);
  p.predicted.pop_back();
  expect_error(p, "predicted");
  p = exact_predictions(3);
  p.truth.push_back(0.f);
  expect_error(p, "truth");
  p = exact_predictions(3);
  p.joints = 21;
  expect_error(p, "joints");
  p = exact_predictions(3);
  p.joint_names[4] = "rh_MFJ4";
  expect_error(p, "joint_names");
  p = exact_predictions(3);
  p.joint_names.pop_back();
  expect_error(p, "joint_names");
  p = exact_predictions(3);
  p.image_error_mm = {1.0, 2.0};
  expect_error(p, "image_error_mm");
  p = exact_predictions(3);
  p.frames = 0;
  p.predicted.clear();
  p.truth.clear();
  expect_error(p, "frames");
  p = exact_predictions(3);
  p.predicted[size_t(kTestJoints + 2)] = std::nanf("");
  expect_error(p, "predicted");
  try {
    compute_metrics(p);
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 1, joint FFJ2"), std::string::npos) << e.what();
  }
  // Joint names with or without the URDF prefix are both the §3 order.
  p = exact_predictions(3);
  for (std::string& n : p.joint_names) n = n.substr(3);
  EXPECT_NO_THROW(compute_metrics(p));
}

}  // namespace
}  // namespace transteleop
