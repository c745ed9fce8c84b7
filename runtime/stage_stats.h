// Latency statistics of a real-time loop's stages: each stage keeps its last `capacity`
// durations in a ring, so recording allocates nothing; summaries (median, p99, max) and the
// table are made outside the loop.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace transteleop {

class DurationSamples {
 public:
  explicit DurationSamples(size_t capacity = 36000);  // an hour at 10 Hz
  void add(double duration_s);
  int64_t count() const { return count_; }  // every sample ever added
  std::vector<double> kept() const;         // the last min(count, capacity), oldest first
  void clear();

 private:
  std::vector<double> ring_;
  size_t next_ = 0;
  int64_t count_ = 0;
};

// Nearest-rank percentile of the samples (0 < p <= 100): the smallest sample with at least p %
// of the samples at or below it; 0 for no samples.
double percentile(std::vector<double> samples, double p);

struct DurationSummary {
  int64_t count = 0;  // all samples
  size_t kept = 0;    // the samples the figures come from
  double median_s = 0.0, p99_s = 0.0, max_s = 0.0;
};
DurationSummary summarize(const DurationSamples& samples);

struct StageRow {
  std::string stage;
  DurationSummary summary;
};
// A fixed-width text table, one row a stage:
//   stage           count  median ms     p99 ms     max ms
//   inference         100      12.31      15.02      16.40
std::string format_stage_table(const std::vector<StageRow>& rows);

}  // namespace transteleop
