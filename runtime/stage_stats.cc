#include "runtime/stage_stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace transteleop {

DurationSamples::DurationSamples(size_t capacity) : ring_() {
  TT_CHECK(capacity > 0, "a sample ring needs room for one sample");
  ring_.reserve(capacity);
}

void DurationSamples::add(double duration_s) {
  if (ring_.size() < ring_.capacity()) {
    ring_.push_back(duration_s);
  } else {
    ring_[next_] = duration_s;
    next_ = (next_ + 1) % ring_.size();
  }
  ++count_;
}

std::vector<double> DurationSamples::kept() const {
  std::vector<double> out;
  out.reserve(ring_.size());
  // Once full, next_ is the oldest sample.
  for (size_t i = 0; i < ring_.size(); ++i) out.push_back(ring_[(next_ + i) % ring_.size()]);
  return out;
}

void DurationSamples::clear() {
  ring_.clear();
  next_ = 0;
  count_ = 0;
}

double percentile(std::vector<double> samples, double p) {
  TT_CHECK(p > 0.0 && p <= 100.0, "percentile ", p);
  if (samples.empty()) return 0.0;
  const size_t n = samples.size();
  const size_t rank = std::max<size_t>(1, size_t(std::ceil(p / 100.0 * double(n))));
  std::nth_element(samples.begin(), samples.begin() + (rank - 1), samples.end());
  return samples[rank - 1];
}

DurationSummary summarize(const DurationSamples& samples) {
  DurationSummary s;
  const std::vector<double> kept = samples.kept();
  s.count = samples.count();
  s.kept = kept.size();
  if (kept.empty()) return s;
  s.median_s = percentile(kept, 50.0);
  s.p99_s = percentile(kept, 99.0);
  s.max_s = *std::max_element(kept.begin(), kept.end());
  return s;
}

std::string format_stage_table(const std::vector<StageRow>& rows) {
  std::string out;
  char line[160];
  std::snprintf(line, sizeof line, "%-22s %8s %10s %10s %10s\n", "stage", "count", "median ms",
                "p99 ms", "max ms");
  out += line;
  for (const StageRow& r : rows) {
    std::snprintf(line, sizeof line, "%-22s %8lld %10.2f %10.2f %10.2f\n", r.stage.c_str(),
                  static_cast<long long>(r.summary.count), 1e3 * r.summary.median_s,
                  1e3 * r.summary.p99_s, 1e3 * r.summary.max_s);
    out += line;
  }
  return out;
}

}  // namespace transteleop
