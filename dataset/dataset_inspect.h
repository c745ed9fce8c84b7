// What `transteleop dataset inspect DIR` reports: every shard under DIR read and every sample's
// checksums verified, counts per split, rejected-candidate counts, joint histograms, retargeting
// residuals, and a contact sheet of a few pairs.
#pragma once

#include <cstdint>
#include <cstdio>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/progress.h"
#include "dataset/sample.h"
#include "dataset/shard_format.h"

namespace transteleop {

// The shard files under dir: dir/<split>/shard-*.h5 for train, val, test (and dir/*.h5), sorted
// by split then name. Partial files (*.h5.partial) are listed separately.
struct ShardFiles {
  std::vector<std::string> shards;
  std::vector<std::string> partial;
};
ShardFiles find_shard_files(const std::string& dir);

struct SplitSummary {
  int64_t shards = 0, pairs = 0;
  RejectCounts rejected;
};

struct JointHistogram {
  std::string name;
  double lower_rad = 0, upper_rad = 0;  // the histogram's range (the release limits)
  std::vector<int64_t> bins;            // equal-width bins over [lower, upper]
  int64_t below = 0, above = 0;         // samples outside the range
  double mean_rad = 0, sd_rad = 0;
};

struct DatasetSummary {
  std::string dir;
  ShardFiles files;
  SplitSummary splits[3];  // train, val, test (kSplitNames order); other names count as test
  int64_t samples_verified = 0;  // read with Fletcher32 and CRC-32 checked
  int64_t problem_count = 0;     // damaged samples + unreadable shards
  std::vector<std::string> problems;  // the first few messages (shard file and sample named)
  std::vector<JointHistogram> joints;
  double tip_error_mean_mm = 0, tip_error_max_mm = 0;  // over all fingertips of all pairs
  std::vector<std::string> origins;  // distinct origins seen
};

// Reads every sample of every shard (a progress bar on `log` when it is not null). Damage is
// recorded, not thrown: the summary lists it and the inspection goes on with the next sample.
// Throws Error only when dir is not a directory or holds no shard.
DatasetSummary inspect_dataset(const std::string& dir, FILE* log = stderr,
                               ProgressStyle style = ProgressStyle::kAuto, int histogram_bins = 20);

// The text report: per-split counts, rejects, verification, residuals, one histogram line per
// joint.
std::string format_dataset_summary(const DatasetSummary& summary);

// `count` pairs spread evenly over the verified samples of the dataset, with their captions
// ("train shard 3 #17").
void pick_pairs(const DatasetSummary& summary, int count, std::vector<Pair>* pairs,
                std::vector<std::string>* captions);

// One row per pair: human crop | robot crop | robot crop with the alpha map (green) and the 15
// keypoints (one colour per finger, TH FF MF RF LF). Tiles are tile_px square. BGR.
cv::Mat3b pair_contact_sheet(const std::vector<Pair>& pairs, const std::vector<std::string>& captions,
                             int tile_px = 192);

}  // namespace transteleop
