#include "render/hand_crop.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"
#include "render/crop_sampling.h"

namespace transteleop {

using namespace crop_sampling;

namespace {

// Label of blob pixels beyond the wrist (hand_crop.h: the forearm cut): not hand, never a seed.
constexpr int kForearmLabel = -2;
// Rows averaged on each side when smoothing the width profile (sensor noise at the silhouette).
constexpr int kProfileSmoothingRows = 2;

// Position along the forearm direction a of a padded pixel index: frame pixel (x, y) has
// t = floor(x cos a + y sin a), the same for a window as for the whole frame.
struct ProfileAxis {
  double dx, dy;
  int pcols;
  cv::Point origin;
  int operator()(int i) const {
    const int x = i % pcols - 1 + origin.x, y = i / pcols - 1 + origin.y;
    return static_cast<int>(std::floor(x * dx + y * dy));
  }
};

// The forearm cut's wrist (hand_crop.h) on the blob in `queue` (padded indices): its position
// t_w (pixels with t > t_w are the forearm), or no value when the blob has no wrist neck.
std::optional<int> find_wrist(const std::vector<int>& queue, const float* depth_p,
                              const ProfileAxis& t_of, const HandCropOptions& o,
                              CropScratch* scratch) {
  int t_min = std::numeric_limits<int>::max(), t_max = std::numeric_limits<int>::min();
  for (int i : queue) {
    const int t = t_of(i);
    t_min = std::min(t_min, t);
    t_max = std::max(t_max, t);
  }
  // Width profile: per row t, the sum of the depths (= the row's metric width times the focal
  // length: a pixel at depth z is z / f wide) and the pixel count, then smoothed.
  const int n = t_max - t_min + 1;
  std::vector<double>& width = scratch->profile_width;
  std::vector<double>& count = scratch->profile_count;
  width.assign(n, 0.0);
  count.assign(n, 0.0);
  for (int i : queue) {
    const int t = t_of(i) - t_min;
    width[t] += depth_p[i];
    count[t] += 1.0;
  }
  std::vector<double>& smooth_w = scratch->profile_smooth_width;
  std::vector<double>& smooth_n = scratch->profile_smooth_count;
  smooth_w.assign(n, 0.0);
  smooth_n.assign(n, 0.0);
  for (int t = 0; t < n; ++t) {
    const int a = std::max(0, t - kProfileSmoothingRows);
    const int b = std::min(n - 1, t + kProfileSmoothingRows);
    for (int u = a; u <= b; ++u) {
      smooth_w[t] += width[u];
      smooth_n[t] += count[u];
    }
    smooth_w[t] /= (b - a + 1);
    smooth_n[t] /= (b - a + 1);
  }
  // A neck at t: the forearm side (t, t + K] never narrower than the neck (within 10%), with
  // K = half the neck's width in pixels, and the hand side [t - 2 N, t) widening to
  // wrist_widening times the neck (the palm). The narrowest neck is the wrist.
  std::optional<int> wrist;
  double wrist_width = std::numeric_limits<double>::infinity();
  for (int t = 0; t < n; ++t) {
    const double w = smooth_w[t];
    if (!(w > 0.0) || w >= wrist_width) continue;
    const int forearm_rows = std::max(3, static_cast<int>(std::lround(0.5 * smooth_n[t])));
    if (t + forearm_rows >= n) continue;
    bool forearm_side = true;
    for (int u = t + 1; u <= t + forearm_rows && forearm_side; ++u)
      forearm_side = smooth_w[u] >= 0.9 * w;
    if (!forearm_side) continue;
    const int hand_rows = static_cast<int>(std::lround(2.0 * smooth_n[t]));
    double widest = 0.0;
    for (int u = std::max(0, t - hand_rows); u < t; ++u) widest = std::max(widest, smooth_w[u]);
    if (widest < o.wrist_widening * w) continue;
    wrist = t + t_min + static_cast<int>(std::lround(o.wrist_margin * smooth_n[t]));
    wrist_width = w;
  }
  return wrist;
}

}  // namespace

Eigen::Vector2d CropGeometry::crop_to_frame_px(const Eigen::Vector2d& crop_px) const {
  const double scale = static_cast<double>(box.size_px) / output_size_px;
  return {box.x_px - 0.5 + (crop_px.x() + 0.5) * scale, box.y_px - 0.5 + (crop_px.y() + 0.5) * scale};
}

Eigen::Vector2d CropGeometry::frame_to_crop_px(const Eigen::Vector2d& frame_px) const {
  const double scale = static_cast<double>(box.size_px) / output_size_px;
  return {(frame_px.x() - box.x_px + 0.5) / scale - 0.5, (frame_px.y() - box.y_px + 0.5) / scale - 0.5};
}

void validate_hand_crop(const HandCropOptions& o) {
  const char* what = "HandCropOptions";
  if (o.output_size_px <= 0) throw Error(str(what, ": output_size_px must be > 0, found ", o.output_size_px));
  if (!finite_positive(o.max_depth_mm)) throw Error(str(what, ": max_depth_mm must be finite and > 0, found ", o.max_depth_mm));
  if (!finite_positive(o.cube_size_mm)) throw Error(str(what, ": cube_size_mm must be finite and > 0, found ", o.cube_size_mm));
  if (o.padding_px < 0) throw Error(str(what, ": padding_px must be >= 0, found ", o.padding_px));
  if (!finite_positive(o.segment_gap_mm)) throw Error(str(what, ": segment_gap_mm must be finite and > 0, found ", o.segment_gap_mm));
  if (!finite_positive(o.segment_extent_mm)) throw Error(str(what, ": segment_extent_mm must be finite and > 0, found ", o.segment_extent_mm));
  if (o.min_hand_pixels < 1) throw Error(str(what, ": min_hand_pixels must be >= 1, found ", o.min_hand_pixels));
  if (o.max_seeds < 1) throw Error(str(what, ": max_seeds must be >= 1, found ", o.max_seeds));
  if (!std::isfinite(o.forearm_direction_rad))
    throw Error(str(what, ": forearm_direction_rad must be finite, found ", o.forearm_direction_rad));
  if (!(o.wrist_margin >= 0.0 && std::isfinite(o.wrist_margin)))
    throw Error(str(what, ": wrist_margin must be finite and >= 0, found ", o.wrist_margin));
  if (!(o.wrist_widening > 1.0 && std::isfinite(o.wrist_widening)))
    throw Error(str(what, ": wrist_widening must be finite and > 1, found ", o.wrist_widening));
}

void crop_hand(const cv::Mat& depth_in, cv::Point origin_px, const HandCropOptions& o,
               CropResult* result, CropScratch* scratch_in) {
  TT_CHECK(result != nullptr);
  validate_hand_crop(o);
  CropScratch local;
  CropScratch& scratch = scratch_in ? *scratch_in : local;
  const cv::Mat1f& depth = depth_as_float(depth_in, "crop_hand", &scratch.depth_mm);
  const int rows = depth.rows, cols = depth.cols;
  const float max_depth = static_cast<float>(o.max_depth_mm);
  auto valid = [&](float d) { return d > 0.0f && d <= max_depth; };  // false for NaN

  result->found = false;
  result->failure.clear();
  result->hand_pixels = 0;
  result->forearm_pixels = 0;
  result->keypoints_crop_px.clear();
  result->geometry.output_size_px = o.output_size_px;

  // Region growing from the nearest unvisited reading. The label image is padded by one pixel
  // on every side, so the 8 neighbours of any image pixel are at fixed index offsets with no
  // bounds checks: label -1 = padding or no valid reading, 0 = valid and not yet in a blob,
  // k > 0 = in the k-th blob tried. depth_p is the depth at the same padded index.
  const int pcols = cols + 2;
  scratch.label.create(rows + 2, pcols);
  scratch.label.setTo(-1);
  scratch.padded_depth.resize(static_cast<size_t>(rows + 2) * pcols);
  int* lab = scratch.label.ptr<int>(0);
  float* depth_p = scratch.padded_depth.data();
  bool any_valid = false;
  // The first seed is found in the same pass: the nearest valid reading, ties to the first in
  // raster order (the padded order is the image's).
  float first_nearest = std::numeric_limits<float>::infinity();
  int first_seed = -1;
  for (int r = 0; r < rows; ++r) {
    const float* row = depth.ptr<float>(r);
    const int base = (r + 1) * pcols + 1;
    for (int c = 0; c < cols; ++c) {
      const float d = row[c];
      depth_p[base + c] = d;
      if (valid(d)) {
        lab[base + c] = 0;
        any_valid = true;
        if (d < first_nearest) {
          first_nearest = d;
          first_seed = base + c;
        }
      }
    }
  }
  const int offsets[8] = {-pcols - 1, -pcols, -pcols + 1, -1, 1, pcols - 1, pcols, pcols + 1};
  std::vector<int>& queue = scratch.queue;
  int label = 0, largest_rejected = 0;
  const int total = (rows + 2) * pcols;
  for (int attempt = 0; any_valid && attempt < o.max_seeds; ++attempt) {
    float nearest = first_nearest;
    int seed = first_seed;
    if (attempt > 0) {
      nearest = std::numeric_limits<float>::infinity();
      seed = -1;
      for (int i = 0; i < total; ++i)  // raster order: ties go to the first, as in any window
        if (lab[i] == 0 && depth_p[i] < nearest) {
          nearest = depth_p[i];
          seed = i;
        }
    }
    if (seed < 0) break;
    ++label;
    const float limit = nearest + static_cast<float>(o.segment_extent_mm);
    const float gap = static_cast<float>(o.segment_gap_mm);
    queue.clear();
    queue.push_back(seed);
    lab[seed] = label;
    double sum_mm = 0.0;
    for (size_t head = 0; head < queue.size(); ++head) {
      const int i = queue[head];
      const float d = depth_p[i];
      sum_mm += d;
      for (int offset : offsets) {
        const int j = i + offset;
        if (lab[j] != 0) continue;
        const float e = depth_p[j];
        if (e > limit || std::abs(e - d) >= gap) continue;
        lab[j] = label;
        queue.push_back(j);
      }
    }
    if (static_cast<int>(queue.size()) < o.min_hand_pixels) {
      largest_rejected = std::max(largest_rejected, static_cast<int>(queue.size()));
      continue;
    }
    // The forearm cut: the blob's pixels beyond the wrist leave the hand (and the crop).
    int forearm_pixels = 0;
    const ProfileAxis t_of{std::cos(o.forearm_direction_rad), std::sin(o.forearm_direction_rad),
                           pcols, origin_px};
    int cut_t = std::numeric_limits<int>::max();  // crop pixels with t > cut_t are background
    if (o.cut_forearm) {
      cut_t = std::numeric_limits<int>::min();  // no wrist: the hand's last row
      for (int i : queue) cut_t = std::max(cut_t, t_of(i));
      if (const std::optional<int> wrist = find_wrist(queue, depth_p, t_of, o, &scratch)) {
        cut_t = *wrist;
        size_t kept = 0;
        for (int i : queue) {
          if (t_of(i) > *wrist) {
            lab[i] = kForearmLabel;
            sum_mm -= depth_p[i];
          } else {
            queue[kept++] = i;
          }
        }
        forearm_pixels = static_cast<int>(queue.size() - kept);
        queue.resize(kept);
        // A hand side smaller than a hand is no hand: this blob is tried no further.
        if (static_cast<int>(kept) < o.min_hand_pixels) {
          largest_rejected = std::max(largest_rejected, static_cast<int>(kept));
          continue;
        }
      }
    }
    const int blob = static_cast<int>(queue.size());
    // Bounding box: the rows from the extreme padded indices, the columns from a scan of the
    // blob's rows (no per-pixel division).
    int i_min = queue[0], i_max = queue[0];
    for (int i : queue) {
      i_min = std::min(i_min, i);
      i_max = std::max(i_max, i);
    }
    const int y_min = i_min / pcols - 1, y_max = i_max / pcols - 1;
    int x_min = cols, x_max = -1;
    for (int r = y_min; r <= y_max; ++r) {
      const int* row_label = lab + (r + 1) * pcols + 1;
      for (int c = 0; c < x_min; ++c)
        if (row_label[c] == label) {
          x_min = c;
          break;
        }
      for (int c = cols - 1; c > x_max; --c)
        if (row_label[c] == label) {
          x_max = c;
          break;
        }
    }
    // The hand: mean depth, square padded box (frame coordinates), crop.
    result->found = true;
    result->hand_pixels = blob;
    result->forearm_pixels = forearm_pixels;
    result->seed_px = cv::Point(seed % pcols - 1 + origin_px.x, seed / pcols - 1 + origin_px.y);
    result->window.centre_mm = sum_mm / blob;
    result->window.half_range_mm = 0.5 * o.cube_size_mm;
    result->geometry.box = square_box(x_min + origin_px.x, y_min + origin_px.y,
                                      x_max + origin_px.x, y_max + origin_px.y, o.padding_px);
    const cv::Mat1i& labels = scratch.label;
    const auto before_cut = [&](int r, int c) { return t_of((r + 1) * pcols + c + 1) <= cut_t; };
    if (o.keep_only_hand) {
      sample_crop(depth, origin_px, result->geometry, result->window,
                  [&](float, int r, int c) { return labels(r + 1, c + 1) == label; }, &result->image);
    } else {
      sample_crop(depth, origin_px, result->geometry, result->window,
                  [&](float d, int r, int c) {
                    return d <= max_depth && labels(r + 1, c + 1) != kForearmLabel && before_cut(r, c);
                  },
                  &result->image);
    }
    return;
  }
  result->image.create(o.output_size_px, o.output_size_px);
  result->image.setTo(1.0f);
  if (!any_valid) {
    result->failure = str("no hand: no depth reading in (0, ", o.max_depth_mm, "] mm in ",
                          frame_description(depth, origin_px));
  } else {
    result->failure = str("no hand: the ", label, " nearest blobs of ", frame_description(depth, origin_px),
                          " have at most ", largest_rejected, " px, fewer than min_hand_pixels = ",
                          o.min_hand_pixels);
  }
}

CropResult crop_hand(const cv::Mat& depth_mm, const HandCropOptions& options, cv::Point origin_px) {
  CropResult result;
  crop_hand(depth_mm, origin_px, options, &result);
  return result;
}

}  // namespace transteleop
