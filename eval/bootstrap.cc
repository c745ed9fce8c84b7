#include "eval/bootstrap.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace transteleop {

namespace {

// splitmix64: a fixed, specified generator, so the indices are the same on every platform.
uint64_t splitmix64(uint64_t* state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void check_options(const BootstrapOptions& o) {
  if (o.resamples < 2) throw Error(str("bootstrap: resamples must be >= 2, found ", o.resamples));
  if (!(o.confidence > 0 && o.confidence < 1))
    throw Error(str("bootstrap: confidence must be in (0, 1), found ", o.confidence));
}

}  // namespace

void bootstrap_indices(int64_t frames, uint64_t seed, int b, std::vector<int32_t>* indices) {
  TT_CHECK(frames > 0 && frames < (int64_t(1) << 31), "frames ", frames);
  uint64_t state = seed ^ (0xd1b54a32d192ed03ULL * uint64_t(b + 1));
  indices->resize(size_t(frames));
  // Multiply-shift maps a 64-bit draw to [0, frames); its bias is below frames / 2^64.
  for (int64_t i = 0; i < frames; ++i)
    (*indices)[size_t(i)] =
        int32_t((static_cast<unsigned __int128>(splitmix64(&state)) * uint64_t(frames)) >> 64);
}

double quantile(std::vector<double>* values, double q) {
  TT_CHECK(!values->empty() && q >= 0 && q <= 1, "quantile ", q, " of ", values->size());
  std::sort(values->begin(), values->end());
  const double position = q * double(values->size() - 1);
  const size_t below = size_t(std::floor(position));
  const size_t above = std::min(below + 1, values->size() - 1);
  const double w = position - double(below);
  return (1 - w) * (*values)[below] + w * (*values)[above];
}

std::vector<Interval> bootstrap_mean_intervals(
    const std::vector<const std::vector<double>*>& columns, const BootstrapOptions& options) {
  check_options(options);
  if (columns.empty()) return {};
  const size_t frames = columns[0]->size();
  for (const std::vector<double>* c : columns)
    TT_CHECK(c->size() == frames, "bootstrap columns of ", c->size(), " and ", frames, " frames");
  const size_t B = size_t(options.resamples);
  std::vector<std::vector<double>> means(columns.size(), std::vector<double>(B));
  std::vector<int32_t> indices;
  for (size_t b = 0; b < B; ++b) {
    bootstrap_indices(int64_t(frames), options.seed, int(b), &indices);
    for (size_t c = 0; c < columns.size(); ++c) {
      const std::vector<double>& x = *columns[c];
      double sum = 0;
      for (int32_t i : indices) sum += x[size_t(i)];
      means[c][b] = sum / double(frames);
    }
  }
  std::vector<Interval> out(columns.size());
  for (size_t c = 0; c < columns.size(); ++c) {
    out[c].lo = quantile(&means[c], (1 - options.confidence) / 2);
    out[c].hi = quantile(&means[c], (1 + options.confidence) / 2);
  }
  return out;
}

std::vector<Interval> bootstrap_curve_intervals(const std::vector<int32_t>& bin, int points,
                                                const BootstrapOptions& options) {
  check_options(options);
  TT_CHECK(!bin.empty() && points > 0, "curve of ", bin.size(), " frames, ", points, " points");
  const size_t B = size_t(options.resamples);
  std::vector<std::vector<double>> fraction(static_cast<size_t>(points), std::vector<double>(B));
  std::vector<int32_t> indices;
  std::vector<int64_t> count(size_t(points) + 1);
  for (size_t b = 0; b < B; ++b) {
    bootstrap_indices(int64_t(bin.size()), options.seed, int(b), &indices);
    std::fill(count.begin(), count.end(), 0);
    for (int32_t i : indices) ++count[size_t(bin[size_t(i)])];
    int64_t below = 0;  // frames counted at point p: bin <= p
    for (int p = 0; p < points; ++p) {
      below += count[size_t(p)];
      fraction[size_t(p)][b] = double(below) / double(bin.size());
    }
  }
  std::vector<Interval> out(static_cast<size_t>(points));
  for (int p = 0; p < points; ++p) {
    out[size_t(p)].lo = quantile(&fraction[size_t(p)], (1 - options.confidence) / 2);
    out[size_t(p)].hi = quantile(&fraction[size_t(p)], (1 + options.confidence) / 2);
  }
  return out;
}

}  // namespace transteleop
