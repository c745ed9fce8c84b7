#include "runtime/hand_postprocess.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/rng.h"
#include "tests/runtime/runtime_test_support.h"

namespace transteleop {
namespace {

constexpr double kPi = std::numbers::pi;

using testing::ShadowJoints;

HandPostprocessConfig only(bool filter, bool coupling, double cap) {
  HandPostprocessConfig c;
  c.one_euro.enabled = filter;
  c.coupling = coupling;
  c.max_step_rad = cap;
  return c;
}

// ---- One-Euro ----

TEST(OneEuroFilterTest, StepWithoutBetaIsTheFirstOrderLowPass) {
  // beta = 0: a fixed cutoff, so a unit step gives y_n = 1 - (1 - a)^n with
  // a = 2 pi f dt / (1 + 2 pi f dt).
  const double f = 1.0, dt = 0.1;
  OneEuroFilter filter({.enabled = true, .min_cutoff_hz = f, .beta = 0.0, .d_cutoff_hz = 1.0});
  EXPECT_EQ(filter.filter(0.0, dt), 0.0);  // the first sample passes unchanged
  const double a = 2 * kPi * f * dt / (1 + 2 * kPi * f * dt);
  for (int n = 1; n <= 20; ++n) {
    SCOPED_TRACE(n);
    EXPECT_NEAR(filter.filter(1.0, dt), 1.0 - std::pow(1.0 - a, n), 1e-12);
  }
}

TEST(OneEuroFilterTest, FirstStepWithBetaRaisesTheCutoffBySpeed) {
  // Worked by hand: from 0, a step to 1 after dt = 0.1 s is a speed of 10 /s; the speed's
  // low-pass (d_cutoff 1 Hz) keeps a_d * 10 of it, which raises the cutoff to
  // min_cutoff + beta * a_d * 10.
  const double dt = 0.1, min_cutoff = 1.0, beta = 0.5, d_cutoff = 1.0;
  OneEuroFilter filter(
      {.enabled = true, .min_cutoff_hz = min_cutoff, .beta = beta, .d_cutoff_hz = d_cutoff});
  filter.filter(0.0, dt);
  const double a_d = 2 * kPi * d_cutoff * dt / (1 + 2 * kPi * d_cutoff * dt);
  const double speed = a_d * 10.0;
  const double cutoff = min_cutoff + beta * speed;
  const double a = 2 * kPi * cutoff * dt / (1 + 2 * kPi * cutoff * dt);
  EXPECT_NEAR(filter.filter(1.0, dt), a, 1e-12);
  EXPECT_NEAR(filter.speed(), speed, 1e-12);
  // A faster cutoff than beta = 0 gives: less lag on a moving signal.
  OneEuroFilter slow(
      {.enabled = true, .min_cutoff_hz = min_cutoff, .beta = 0.0, .d_cutoff_hz = d_cutoff});
  slow.filter(0.0, dt);
  EXPECT_LT(slow.filter(1.0, dt), a);
}

TEST(OneEuroFilterTest, ConstantInputStaysPutAndResetForgets) {
  OneEuroFilter filter;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(filter.filter(0.7, 0.1), 0.7);
  filter.reset();
  EXPECT_EQ(filter.filter(-0.3, 0.1), -0.3);
}

// ---- Cap, limits, coupling ----

TEST(HandPostprocessTest, CapMovesAtMostMaxStepPerCommand) {
  const ShadowJoints s;
  HandPostprocess post(only(false, false, 0.1), s.names, s.lower, s.upper);
  const int j = s.index("rh_FFJ3");  // limits 0 .. 1.571
  std::vector<float> raw(22, 0.0f);
  ASSERT_TRUE(post.process(raw.data(), 0.0));
  EXPECT_EQ(post.command_rad()[j], 0.0);  // the first command is not capped
  raw[j] = 1.0f;
  for (int n = 1; n <= 12; ++n) {
    ASSERT_TRUE(post.process(raw.data(), 0.1 * n));
    EXPECT_NEAR(post.command_rad()[j], std::min(1.0, 0.1 * n), 1e-9) << "step " << n;
  }
  raw[j] = 0.75f;  // and back down, 0.1 a step: 0.9, 0.8, then the target
  const double want[] = {0.9, 0.8, 0.75, 0.75};
  for (int n = 0; n < 4; ++n) {
    ASSERT_TRUE(post.process(raw.data(), 2.0 + 0.1 * n));
    EXPECT_NEAR(post.command_rad()[j], want[n], 1e-6) << "step " << n;
  }
}

TEST(HandPostprocessTest, ClampsToTheJointLimits) {
  const ShadowJoints s;
  HandPostprocess post(only(false, false, 0.0), s.names, s.lower, s.upper);
  std::vector<float> raw(22);
  for (int j = 0; j < 22; ++j) raw[j] = (j % 2) ? 5.0f : -5.0f;
  ASSERT_TRUE(post.process(raw.data(), 0.0));
  for (int j = 0; j < 22; ++j)
    EXPECT_EQ(post.command_rad()[j], (j % 2) ? s.upper[j] : s.lower[j]) << s.names[j];
}

TEST(HandPostprocessTest, CouplingKeepsJ0AndPutsJ1AtMostJ2) {
  const ShadowJoints s;
  HandPostprocess post(only(false, true, 0.0), s.names, s.lower, s.upper);
  std::vector<float> raw(22, 0.0f);
  const int ff1 = s.index("rh_FFJ1"), ff2 = s.index("rh_FFJ2");
  const int mf1 = s.index("rh_MFJ1"), mf2 = s.index("rh_MFJ2");
  const int lf1 = s.index("rh_LFJ1"), lf2 = s.index("rh_LFJ2");
  const int th1 = s.index("rh_THJ1"), th2 = s.index("rh_THJ2");
  raw[ff1] = 1.0f, raw[ff2] = 0.4f;  // J1 > J2: both J0 / 2 = 0.7
  raw[mf1] = 0.3f, raw[mf2] = 0.9f;  // already J1 <= J2: unchanged
  raw[lf1] = 2.0f, raw[lf2] = 0.5f;  // J1 clamped to 1.571 first, then (1.571 + 0.5) / 2
  raw[th1] = 1.2f, raw[th2] = 0.1f;  // the thumb is not coupled
  ASSERT_TRUE(post.process(raw.data(), 0.0));
  const std::vector<double>& q = post.command_rad();
  EXPECT_NEAR(q[ff1], 0.7, 1e-6);
  EXPECT_NEAR(q[ff2], 0.7, 1e-6);
  EXPECT_NEAR(q[mf1], 0.3, 1e-6);
  EXPECT_NEAR(q[mf2], 0.9, 1e-6);
  EXPECT_NEAR(q[lf1], (s.upper[lf1] + 0.5) / 2, 1e-6);
  EXPECT_NEAR(q[lf2], (s.upper[lf1] + 0.5) / 2, 1e-6);
  EXPECT_NEAR(q[th1], 1.2, 1e-6);
  EXPECT_NEAR(q[th2], 0.1, 1e-6);
  EXPECT_EQ(post.coupled_indices().size(), 4u);

  HandPostprocess off(only(false, false, 0.0), s.names, s.lower, s.upper);
  ASSERT_TRUE(off.process(raw.data(), 0.0));
  EXPECT_NEAR(off.command_rad()[ff1], 1.0, 1e-6);  // without it J1 > J2 goes through
}

TEST(HandPostprocessTest, EveryCommandMeetsLimitsCouplingAndCapOnRandomInput) {
  const ShadowJoints s;
  HandPostprocessConfig c;  // everything on, the defaults
  HandPostprocess post(c, s.names, s.lower, s.upper);
  Rng rng(17);
  std::vector<float> raw(22);
  std::vector<double> prev;
  for (int n = 0; n < 500; ++n) {
    for (int j = 0; j < 22; ++j) raw[j] = float(rng.uniform(s.lower[j] - 0.5, s.upper[j] + 0.5));
    ASSERT_TRUE(post.process(raw.data(), 0.1 * n));
    const std::vector<double>& q = post.command_rad();
    for (int j = 0; j < 22; ++j) {
      ASSERT_GE(q[j], s.lower[j]) << s.names[j] << " step " << n;
      ASSERT_LE(q[j], s.upper[j]) << s.names[j] << " step " << n;
      if (!prev.empty()) {
        ASSERT_LE(std::abs(q[j] - prev[j]), c.max_step_rad + 1e-12);
      }
    }
    for (const auto& [j1, j2] : post.coupled_indices()) ASSERT_LE(q[j1], q[j2]) << "step " << n;
    prev = q;
  }
}

TEST(HandPostprocessTest, NonFiniteOrOldPredictionChangesNothing) {
  const ShadowJoints s;
  HandPostprocess post(HandPostprocessConfig{}, s.names, s.lower, s.upper);
  std::vector<float> raw(22, 0.2f);
  ASSERT_TRUE(post.process(raw.data(), 1.0));
  const std::vector<double> before = post.command_rad();
  raw[5] = std::nanf("");
  EXPECT_FALSE(post.process(raw.data(), 1.1));
  raw[5] = INFINITY;
  EXPECT_FALSE(post.process(raw.data(), 1.1));
  raw[5] = 0.9f;
  EXPECT_FALSE(post.process(raw.data(), 1.0));  // not after the last prediction
  EXPECT_EQ(post.command_rad(), before);
  EXPECT_TRUE(post.process(raw.data(), 1.1));
  EXPECT_NE(post.command_rad(), before);
}

TEST(HandPostprocessTest, RejectsJointsItCannotWorkWith) {
  const ShadowJoints s;
  HandPostprocessConfig c;
  c.coupled_j1_j2 = {{"rh_FFJ0", "rh_FFJ2"}};
  try {
    HandPostprocess post(c, s.names, s.lower, s.upper);
    FAIL() << "an unknown coupled joint was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'rh_FFJ0'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("did you mean 'rh_FFJ"), std::string::npos) << e.what();
  }
  std::vector<double> short_lower(s.lower.begin(), s.lower.end() - 1);
  EXPECT_THROW(HandPostprocess(HandPostprocessConfig{}, s.names, short_lower, s.upper), Error);
  std::vector<double> swapped = s.lower;
  swapped[0] = s.upper[0] + 1.0;
  EXPECT_THROW(HandPostprocess(HandPostprocessConfig{}, s.names, swapped, s.upper), Error);
}

// ---- Config ----

HandPostprocessConfig read(const std::string& yaml) {
  return read_hand_postprocess_config(ConfigReader::parse(yaml, "test.yaml"));
}

TEST(HandPostprocessConfigTest, ReadsEveryKey) {
  const HandPostprocessConfig c = read(
      "one_euro: {enabled: false, min_cutoff_hz: 2.5, beta: 0.1, d_cutoff_hz: 3}\n"
      "coupling: {enabled: true, pairs: [[a1, a2], [b1, b2]]}\n"
      "max_step_rad: 0.05\n");
  EXPECT_FALSE(c.one_euro.enabled);
  EXPECT_EQ(c.one_euro.min_cutoff_hz, 2.5);
  EXPECT_EQ(c.one_euro.beta, 0.1);
  EXPECT_EQ(c.one_euro.d_cutoff_hz, 3.0);
  ASSERT_EQ(c.coupled_j1_j2.size(), 2u);
  EXPECT_EQ(c.coupled_j1_j2[1].first, "b1");
  EXPECT_EQ(c.coupled_j1_j2[1].second, "b2");
  EXPECT_EQ(c.max_step_rad, 0.05);
  // An empty section is the defaults.
  const HandPostprocessConfig d = read("{}");
  EXPECT_EQ(d.coupled_j1_j2, HandPostprocessConfig{}.coupled_j1_j2);
  EXPECT_EQ(d.max_step_rad, HandPostprocessConfig{}.max_step_rad);
}

void expect_error(const std::string& yaml, const std::vector<std::string>& parts) {
  try {
    read(yaml);
    ADD_FAILURE() << "accepted: " << yaml;
  } catch (const Error& e) {
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << " lacks " << p;
  }
}

TEST(HandPostprocessConfigTest, RejectsBadValuesNamingThem) {
  expect_error("one_euro: {min_cutof_hz: 1}\n", {"test.yaml", "min_cutof_hz", "min_cutoff_hz"});
  expect_error("one_euro: {beta: -1}\n", {"test.yaml", "beta = -1"});
  expect_error("one_euro: {d_cutoff_hz: 0}\n", {"d_cutoff_hz = 0"});
  expect_error("max_step_rad: -0.1\n", {"max_step_rad = -0.1"});
  expect_error("coupling: {pairs: [[a, b, c]]}\n", {"pairs", "3 names"});
  expect_error("coupling: {pairs: [[a, a]]}\n", {"[a, a]", "twice"});
  expect_error("max_step: 0.1\n", {"max_step", "max_step_rad"});
}

}  // namespace
}  // namespace transteleop
