#include "dataset/dataset_inspect.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "dataset/dataset_config.h"
#include "dataset/shard_reader.h"
#include "render/depth_png.h"
#include "render/shadow_builtin.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

constexpr size_t kMaxProblemsListed = 20;

int split_index(const std::string& split) {
  for (int s = 0; s < 3; ++s)
    if (split == kSplitNames[s]) return s;
  return 2;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

void collect(const fs::path& dir, ShardFiles* files) {
  std::vector<std::string> shards, partial;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string path = entry.path().string();
    if (ends_with(path, ".h5")) shards.push_back(path);
    if (ends_with(path, ".h5.partial")) partial.push_back(path);
  }
  std::sort(shards.begin(), shards.end());
  std::sort(partial.begin(), partial.end());
  files->shards.insert(files->shards.end(), shards.begin(), shards.end());
  files->partial.insert(files->partial.end(), partial.begin(), partial.end());
}

}  // namespace

ShardFiles find_shard_files(const std::string& dir) {
  ShardFiles files;
  for (const char* split : kSplitNames) collect(fs::path(dir) / split, &files);
  collect(fs::path(dir), &files);
  return files;
}

DatasetSummary inspect_dataset(const std::string& dir, FILE* log, ProgressStyle style,
                               int histogram_bins) {
  TT_CHECK(histogram_bins >= 1);
  if (!fs::is_directory(dir)) throw Error(str("dataset directory '", dir, "' does not exist"));
  DatasetSummary summary;
  summary.dir = dir;
  summary.files = find_shard_files(dir);
  if (summary.files.shards.empty())
    throw Error(str("no shard (*.h5) under '", dir, "' or its train/ val/ test/ folders"));

  auto problem = [&](const std::string& message) {
    ++summary.problem_count;
    if (summary.problems.size() < kMaxProblemsListed) summary.problems.push_back(message);
  };

  // Pass 1: the attributes (cheap), for the counts and the progress bar's total.
  std::vector<std::string> readable;  // opened one at a time below (a reader holds a block cache)
  int64_t total = 0;
  for (const std::string& path : summary.files.shards) {
    try {
      ShardReader reader(path);
      SplitSummary& split = summary.splits[split_index(reader.info().split)];
      ++split.shards;
      split.pairs += reader.size();
      split.rejected += reader.info().rejected;
      total += reader.size();
      if (std::find(summary.origins.begin(), summary.origins.end(), reader.info().origin) ==
          summary.origins.end())
        summary.origins.push_back(reader.info().origin);
      readable.push_back(path);
    } catch (const Error& e) {
      problem(e.what());
    }
  }

  // Pass 2: every sample, verified; statistics of the good ones.
  const ReleaseJointLimits limits = shadow_release_joint_limits();
  const std::vector<std::string> names = pair_joint_names();
  summary.joints.resize(kPairNumJoints);
  std::vector<double> sum(kPairNumJoints, 0.0), sum_sq(kPairNumJoints, 0.0);
  for (int j = 0; j < kPairNumJoints; ++j) {
    summary.joints[j].name = names[j];
    summary.joints[j].lower_rad = limits.lower_rad[j];
    summary.joints[j].upper_rad = limits.upper_rad[j];
    summary.joints[j].bins.assign(size_t(histogram_bins), 0);
  }
  double tip_sum_mm = 0;
  int64_t tips = 0;
  ProgressBar progress("inspect", total, "pairs", log, log ? style : ProgressStyle::kSilent);
  Pair pair = make_empty_pair();
  for (const std::string& path : readable) {
    ShardReader reader(path);
    for (int64_t i = 0; i < reader.size(); ++i) {
      progress.advance();
      try {
        reader.read(i, &pair);
      } catch (const Error& e) {
        problem(e.what());
        continue;
      }
      ++summary.samples_verified;
      for (int j = 0; j < kPairNumJoints; ++j) {
        JointHistogram& h = summary.joints[j];
        const double q = pair.joints_rad[j];
        sum[j] += q;
        sum_sq[j] += q * q;
        const double t = (q - h.lower_rad) / (h.upper_rad - h.lower_rad);
        if (q < h.lower_rad - 1e-6) {
          ++h.below;
        } else if (q > h.upper_rad + 1e-6) {
          ++h.above;
        } else {
          h.bins[size_t(std::clamp(int(t * histogram_bins), 0, histogram_bins - 1))]++;
        }
      }
      for (float e : pair.retarget_tip_error_m) {
        tip_sum_mm += 1e3 * e;
        summary.tip_error_max_mm = std::max(summary.tip_error_max_mm, 1e3 * double(e));
        ++tips;
      }
    }
  }
  progress.finish();
  const double n = double(std::max<int64_t>(summary.samples_verified, 1));
  for (int j = 0; j < kPairNumJoints; ++j) {
    summary.joints[j].mean_rad = sum[j] / n;
    summary.joints[j].sd_rad =
        std::sqrt(std::max(0.0, sum_sq[j] / n - summary.joints[j].mean_rad * summary.joints[j].mean_rad));
  }
  summary.tip_error_mean_mm = tips > 0 ? tip_sum_mm / double(tips) : 0.0;
  return summary;
}

std::string format_dataset_summary(const DatasetSummary& s) {
  std::string out = str("dataset ", s.dir, ": ", s.files.shards.size(), " shard file(s)");
  if (!s.origins.empty()) {
    out += " (";
    for (size_t i = 0; i < s.origins.size(); ++i) out += str(i ? ", " : "", s.origins[i]);
    out += ")";
  }
  out += "\n";
  char line[256];
  std::snprintf(line, sizeof(line), "  %-6s %7s %10s %12s %10s %10s\n", "split", "shards", "pairs",
                "rejected:tip", "human_crop", "robot_crop");
  out += line;
  SplitSummary all;
  for (int i = 0; i < 4; ++i) {
    const SplitSummary& p = i < 3 ? s.splits[i] : all;
    std::snprintf(line, sizeof(line), "  %-6s %7lld %10lld %12lld %10lld %10lld\n",
                  i < 3 ? kSplitNames[i] : "total", static_cast<long long>(p.shards),
                  static_cast<long long>(p.pairs), static_cast<long long>(p.rejected.retarget),
                  static_cast<long long>(p.rejected.human_crop),
                  static_cast<long long>(p.rejected.robot_crop));
    out += line;
    if (i < 3) {
      all.shards += p.shards;
      all.pairs += p.pairs;
      all.rejected += p.rejected;
    }
  }
  const int64_t drawn = all.pairs + all.rejected.total();
  if (drawn > 0)
    out += str("  rejected candidates: ", all.rejected.total(), " of ", drawn, " drawn (",
               std::lround(1000.0 * double(all.rejected.total()) / double(drawn)) / 10.0, "%)\n");
  out += str("checksums: ", s.samples_verified, " sample(s) verified (Fletcher32 + CRC-32), ",
             s.problem_count, " problem(s)\n");
  for (const std::string& p : s.problems) out += "  " + p + "\n";
  if (s.problem_count > int64_t(s.problems.size()))
    out += str("  ... and ", s.problem_count - int64_t(s.problems.size()), " more\n");
  if (!s.files.partial.empty())
    out += str("unfinished shard files (rerun generate to redo them): ", s.files.partial.size(),
               ", e.g. ", s.files.partial.front(), "\n");
  std::snprintf(line, sizeof(line), "retarget fingertip error: mean %.2f mm, max %.2f mm\n",
                s.tip_error_mean_mm, s.tip_error_max_mm);
  out += line;
  out += "joint histograms (rad, over the release limits; each character is one bin):\n";
  static const char kShades[] = " .:-=+*#%@";
  for (const JointHistogram& h : s.joints) {
    int64_t peak = 0;
    for (int64_t b : h.bins) peak = std::max(peak, b);
    std::string bar;
    for (int64_t b : h.bins)
      bar += b == 0 ? ' ' : kShades[std::clamp(int(std::ceil(9.0 * double(b) / double(peak))), 1, 9)];
    std::snprintf(line, sizeof(line), "  %-5s %6.3f |%s| %6.3f  mean %6.3f  sd %5.3f", h.name.c_str(),
                  h.lower_rad, bar.c_str(), h.upper_rad, h.mean_rad, h.sd_rad);
    out += line;
    if (h.below + h.above > 0) out += str("  outside: ", h.below + h.above);
    out += "\n";
  }
  return out;
}

void pick_pairs(const DatasetSummary& summary, int count, std::vector<Pair>* pairs,
                std::vector<std::string>* captions) {
  pairs->clear();
  captions->clear();
  // Readable shards in order, with their sizes, then `count` evenly spaced global indices.
  std::vector<std::pair<std::string, int64_t>> shards;
  int64_t total = 0;
  for (const std::string& path : summary.files.shards) {
    try {
      ShardReader reader(path);
      shards.emplace_back(path, reader.size());
      total += reader.size();
    } catch (const Error&) {
    }
  }
  if (total == 0 || count <= 0) return;
  for (int j = 0; j < count && j < total; ++j) {
    int64_t g = int64_t((double(j) + 0.5) * double(total) / double(std::min<int64_t>(count, total)));
    for (const auto& [path, size] : shards) {
      if (g >= size) {
        g -= size;
        continue;
      }
      ShardReader reader(path);
      try {
        pairs->push_back(reader.read(g));
        captions->push_back(str(reader.info().split, " shard ", reader.info().shard_index, " #", g));
      } catch (const Error&) {
        // a damaged sample is in the report already; leave it out of the sheet
      }
      break;
    }
  }
}

cv::Mat3b pair_contact_sheet(const std::vector<Pair>& pairs, const std::vector<std::string>& captions,
                             int tile_px) {
  TT_CHECK(captions.empty() || captions.size() == pairs.size(), "one caption per pair");
  const cv::Size tile(tile_px, tile_px);
  const double scale = double(tile_px) / kPairCropSizePx;
  // One colour per finger TH FF MF RF LF (BGR).
  const cv::Scalar finger_colour[kPairNumFingertips] = {
      {0, 0, 255}, {0, 200, 255}, {255, 255, 255}, {255, 128, 0}, {255, 0, 255}};
  std::vector<cv::Mat3b> images;
  std::vector<std::string> labels;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Pair& p = pairs[i];
    cv::Mat3b human, robot, overlay;
    cv::resize(false_colour_crop(p.human_crop), human, tile, 0, 0, cv::INTER_NEAREST);
    cv::resize(false_colour_crop(p.robot_crop), robot, tile, 0, 0, cv::INTER_NEAREST);
    // The alpha map as a green veil over the robot crop: out = (1 - 0.5 a) crop + 0.5 a green.
    cv::Mat1f alpha;
    cv::resize(alpha_map(p.robot_keypoints_px), alpha, tile, 0, 0, cv::INTER_NEAREST);
    overlay = robot.clone();
    for (int r = 0; r < overlay.rows; ++r)
      for (int c = 0; c < overlay.cols; ++c) {
        const float a = 0.5f * alpha(r, c);
        cv::Vec3b& px = overlay(r, c);
        px = cv::Vec3b(cv::saturate_cast<uint8_t>((1 - a) * px[0]),
                       cv::saturate_cast<uint8_t>((1 - a) * px[1] + a * 255),
                       cv::saturate_cast<uint8_t>((1 - a) * px[2]));
      }
    for (int k = 0; k < kPairNumRobotKeypoints; ++k) {
      const Eigen::Vector2f& kp = p.robot_keypoints_px[k];
      // Crop pixel centre (u, v) is at tile coordinates ((u + 0.5) s - 0.5, ...).
      const cv::Point centre(int(std::lround((kp.x() + 0.5) * scale - 0.5)),
                             int(std::lround((kp.y() + 0.5) * scale - 0.5)));
      cv::circle(overlay, centre, std::max(2, tile_px / 64), finger_colour[k / 3], cv::FILLED,
                 cv::LINE_AA);
    }
    images.push_back(human);
    images.push_back(robot);
    images.push_back(overlay);
    const std::string caption = captions.empty() ? "" : captions[i];
    labels.push_back(caption.empty() ? "human" : caption + " human");
    labels.emplace_back("robot");  // (emplace: GCC 12's false -Warray-bounds on a moved temporary)
    labels.emplace_back("keypoints + alpha");
  }
  if (images.empty()) {
    cv::Mat3b empty(tile, cv::Vec3b(40, 40, 40));
    cv::putText(empty, "no pairs", {10, tile_px / 2}, cv::FONT_HERSHEY_PLAIN, 1.0, {255, 255, 255});
    return empty;
  }
  return contact_sheet(images, 3, tile, labels);
}

}  // namespace transteleop
