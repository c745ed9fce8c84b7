#include "eval/bootstrap.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"

namespace transteleop {
namespace {

// A column of 0/1 values with a known mean: its bootstrap interval contains the mean, and with
// four times the frames it is about half as wide (the mean's standard error goes as 1/sqrt(n)).
std::vector<double> alternating(int frames) {
  std::vector<double> x(static_cast<size_t>(frames));
  for (int i = 0; i < frames; ++i) x[size_t(i)] = (i % 4 == 0) ? 1.0 : 0.0;  // mean 0.25
  return x;
}

TEST(BootstrapTest, IntervalContainsTheMeanAndShrinksWithMoreFrames) {
  const BootstrapOptions o;
  const std::vector<double> small = alternating(200), large = alternating(3200);
  const Interval a = bootstrap_mean_intervals({&small}, o)[0];
  const Interval b = bootstrap_mean_intervals({&large}, o)[0];
  EXPECT_LT(a.lo, 0.25);
  EXPECT_GT(a.hi, 0.25);
  EXPECT_LT(b.lo, 0.25);
  EXPECT_GT(b.hi, 0.25);
  // Width ratio sqrt(3200 / 200) = 4 up to resampling noise.
  const double ratio = (a.hi - a.lo) / (b.hi - b.lo);
  EXPECT_GT(ratio, 3.0);
  EXPECT_LT(ratio, 5.0);
  // Normal approximation: half width 1.96 sqrt(0.25 * 0.75 / n).
  EXPECT_NEAR(b.hi - b.lo, 2 * 1.96 * std::sqrt(0.1875 / 3200), 0.003);
}

TEST(BootstrapTest, IndicesAndIntervalsAreDeterministicAndSeeded) {
  std::vector<int32_t> first, again, other;
  bootstrap_indices(1000, 7, 3, &first);
  bootstrap_indices(1000, 7, 3, &again);
  bootstrap_indices(1000, 8, 3, &other);
  EXPECT_EQ(first, again);
  EXPECT_NE(first, other);
  for (int32_t i : first) {
    ASSERT_GE(i, 0);
    ASSERT_LT(i, 1000);
  }
  const std::vector<double> x = alternating(500);
  BootstrapOptions o;
  const Interval a = bootstrap_mean_intervals({&x}, o)[0];
  const Interval b = bootstrap_mean_intervals({&x}, o)[0];
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  o.seed = 99;
  const Interval c = bootstrap_mean_intervals({&x}, o)[0];
  EXPECT_TRUE(c.lo != a.lo || c.hi != a.hi);
}

// A constant column has a zero-width interval at its value.
TEST(BootstrapTest, ConstantColumnHasAPointInterval) {
  const std::vector<double> x(50, 0.125);
  const Interval in = bootstrap_mean_intervals({&x}, BootstrapOptions{})[0];
  EXPECT_DOUBLE_EQ(in.lo, 0.125);
  EXPECT_DOUBLE_EQ(in.hi, 0.125);
}

// The curve intervals are those of the indicator columns (same resamples).
TEST(BootstrapTest, CurveIntervalsEqualTheIndicatorColumnsIntervals) {
  std::vector<int32_t> bin = {0, 1, 1, 2, 3, 3, 3, 1, 0, 2, 2, 3};
  const int points = 3;
  const BootstrapOptions o;
  const std::vector<Interval> curve = bootstrap_curve_intervals(bin, points, o);
  for (int p = 0; p < points; ++p) {
    std::vector<double> indicator;
    for (int32_t b : bin) indicator.push_back(b <= p ? 1.0 : 0.0);
    const Interval in = bootstrap_mean_intervals({&indicator}, o)[0];
    EXPECT_NEAR(curve[size_t(p)].lo, in.lo, 1e-12) << p;
    EXPECT_NEAR(curve[size_t(p)].hi, in.hi, 1e-12) << p;
  }
}

TEST(BootstrapTest, QuantileInterpolatesBetweenOrderStatistics) {
  std::vector<double> v = {4, 1, 3, 2, 5};
  EXPECT_DOUBLE_EQ(quantile(&v, 0.0), 1);
  EXPECT_DOUBLE_EQ(quantile(&v, 1.0), 5);
  EXPECT_DOUBLE_EQ(quantile(&v, 0.5), 3);
  EXPECT_DOUBLE_EQ(quantile(&v, 0.125), 1.5);
}

TEST(BootstrapTest, BadOptionsAreErrors) {
  const std::vector<double> x(10, 1.0);
  BootstrapOptions o;
  o.resamples = 1;
  EXPECT_THROW(bootstrap_mean_intervals({&x}, o), Error);
  o = {};
  o.confidence = 1.0;
  EXPECT_THROW(bootstrap_mean_intervals({&x}, o), Error);
}

}  // namespace
}  // namespace transteleop
