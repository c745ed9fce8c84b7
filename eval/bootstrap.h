// Bootstrap percentile intervals over test frames. Every metric of eval/ is the mean over frames
// of a per-frame number, so one set of resampled frame index lists serves all of them: resample b
// draws `frames` indices uniformly with replacement from a generator seeded by (seed, b), the
// same for every metric and for every run with the same frame count, which is what makes the
// paired difference of two runs (eval/metrics.h paired_difference) paired. The interval is the
// (1 - confidence) / 2 and (1 + confidence) / 2 quantiles of the resampled means (linear
// interpolation between order statistics).
#pragma once

#include <cstdint>
#include <vector>

namespace transteleop {

struct BootstrapOptions {
  int resamples = 1000;
  uint64_t seed = 16;
  double confidence = 0.95;
};

struct Interval {
  double lo = 0, hi = 0;
};

// Resample b's frame indices, (frames) each in [0, frames): a pure function of (frames, seed, b).
void bootstrap_indices(int64_t frames, uint64_t seed, int b, std::vector<int32_t>* indices);

// For each column (frames values each, all the same length), the interval of its mean.
std::vector<Interval> bootstrap_mean_intervals(
    const std::vector<const std::vector<double>*>& columns, const BootstrapOptions& options);

// For a cumulative curve: bin[i] is the first threshold index at which frame i counts (the
// curve's point p is the fraction of frames with bin <= p; bin = points: never). The interval of
// each of the `points` points.
std::vector<Interval> bootstrap_curve_intervals(const std::vector<int32_t>& bin, int points,
                                                const BootstrapOptions& options);

// The q-quantile (0..1) of values (sorted in place), linear between order statistics.
double quantile(std::vector<double>* values, double q);

}  // namespace transteleop
