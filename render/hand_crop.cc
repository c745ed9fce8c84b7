#include "render/hand_crop.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace transteleop {
namespace {

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

// The float mm view of the input: CV_32FC1 as is, CV_16UC1 converted into the scratch buffer.
const cv::Mat1f& depth_as_float(const cv::Mat& depth, const char* what, cv::Mat1f* converted) {
  if (depth.empty())
    throw Error(str(what, ": the depth frame is empty (", depth.cols, "x", depth.rows, ")"));
  if (depth.dims != 2 || (depth.type() != CV_32FC1 && depth.type() != CV_16UC1))
    throw Error(str(what, ": expected a CV_32FC1 or CV_16UC1 depth image in mm, found ",
                    depth.channels(), " channel(s) of depth code ", depth.depth(), " (", depth.cols,
                    "x", depth.rows, ")"));
  if (depth.type() == CV_32FC1) {
    *converted = depth;  // header only, no copy
  } else {
    depth.convertTo(*converted, CV_32F);
  }
  return *converted;
}

// Pads the inclusive pixel bounds, then grows the shorter side symmetrically into a square.
CropBox square_box(int x_min, int y_min, int x_max, int y_max, int padding) {
  x_min -= padding;
  y_min -= padding;
  x_max += padding;
  y_max += padding;
  const int w = x_max - x_min + 1, h = y_max - y_min + 1;
  const int side = std::max(w, h);
  CropBox box;
  box.x_px = x_min - (side - w) / 2;
  box.y_px = y_min - (side - h) / 2;
  box.size_px = side;
  return box;
}

// Nearest-neighbour source index of output index j: floor((j + 0.5) * size / n), exact in
// integers as floor((2j + 1) * size / 2n).
int source_offset(int j, int size, int n) {
  return static_cast<int>((static_cast<int64_t>(2 * j + 1) * size) / (2 * static_cast<int64_t>(n)));
}

// Fills result->image from the box, the window and the reading test `keep(d, frame_x, frame_y)`.
template <typename Keep>
void sample_crop(const cv::Mat1f& depth, cv::Point origin, const CropGeometry& geometry,
                 const DepthWindow& window, Keep keep, cv::Mat1f* image) {
  const int n = geometry.output_size_px;
  image->create(n, n);
  const float lo = static_cast<float>(window.centre_mm - window.half_range_mm);
  const float hi = static_cast<float>(window.centre_mm + window.half_range_mm);
  const double inv_half = 1.0 / window.half_range_mm;
  for (int i = 0; i < n; ++i) {
    float* out = image->ptr<float>(i);
    const int y = geometry.box.y_px + source_offset(i, geometry.box.size_px, n);  // frame row
    const int r = y - origin.y;
    for (int j = 0; j < n; ++j) {
      out[j] = 1.0f;
      if (r < 0 || r >= depth.rows) continue;
      const int x = geometry.box.x_px + source_offset(j, geometry.box.size_px, n);
      const int c = x - origin.x;
      if (c < 0 || c >= depth.cols) continue;
      const float d = depth(r, c);
      if (!(d > 0.0f) || !std::isfinite(d) || d < lo || d > hi || !keep(d, r, c)) continue;
      out[j] = static_cast<float>(std::clamp((d - window.centre_mm) * inv_half, -1.0, 1.0));
    }
  }
}

std::string frame_description(const cv::Mat1f& depth, cv::Point origin) {
  if (origin == cv::Point(0, 0)) return str("the ", depth.cols, "x", depth.rows, " frame");
  return str("the ", depth.cols, "x", depth.rows, " window at (", origin.x, ", ", origin.y, ")");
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
}

void validate_keypoint_crop(const KeypointCropOptions& o) {
  const char* what = "KeypointCropOptions";
  if (o.output_size_px <= 0) throw Error(str(what, ": output_size_px must be > 0, found ", o.output_size_px));
  if (!finite_positive(o.cube_size_mm)) throw Error(str(what, ": cube_size_mm must be finite and > 0, found ", o.cube_size_mm));
  if (o.padding_px < 0) throw Error(str(what, ": padding_px must be >= 0, found ", o.padding_px));
  if (!std::isfinite(o.max_depth_mm) || o.max_depth_mm < 0.0)
    throw Error(str(what, ": max_depth_mm must be finite and >= 0 (0 = no limit), found ", o.max_depth_mm));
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
    const int blob = static_cast<int>(queue.size());
    if (blob < o.min_hand_pixels) {
      largest_rejected = std::max(largest_rejected, blob);
      continue;
    }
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
    result->seed_px = cv::Point(seed % pcols - 1 + origin_px.x, seed / pcols - 1 + origin_px.y);
    result->window.centre_mm = sum_mm / blob;
    result->window.half_range_mm = 0.5 * o.cube_size_mm;
    result->geometry.box = square_box(x_min + origin_px.x, y_min + origin_px.y,
                                      x_max + origin_px.x, y_max + origin_px.y, o.padding_px);
    const cv::Mat1i& labels = scratch.label;
    if (o.keep_only_hand) {
      sample_crop(depth, origin_px, result->geometry, result->window,
                  [&](float, int r, int c) { return labels(r + 1, c + 1) == label; }, &result->image);
    } else {
      sample_crop(depth, origin_px, result->geometry, result->window,
                  [&](float d, int, int) { return d <= max_depth; }, &result->image);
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

CropBox keypoint_crop_box(const std::vector<Eigen::Vector2d>& keypoints, int padding_px) {
  if (keypoints.empty()) throw Error("keypoint crop: no keypoints given");
  if (padding_px < 0) throw Error(str("keypoint crop: padding_px must be >= 0, found ", padding_px));
  int x_min = std::numeric_limits<int>::max(), y_min = x_min;
  int x_max = std::numeric_limits<int>::min(), y_max = x_max;
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const Eigen::Vector2d& p = keypoints[i];
    if (!p.allFinite() || std::abs(p.x()) > 1e6 || std::abs(p.y()) > 1e6)
      throw Error(str("keypoint crop: keypoint ", i, " is at (", p.x(), ", ", p.y(),
                      "), expected finite pixel coordinates"));
    // The pixel containing the point (OpenCV convention: pixel k covers [k - 0.5, k + 0.5)).
    const int x = static_cast<int>(std::floor(p.x() + 0.5)), y = static_cast<int>(std::floor(p.y() + 0.5));
    x_min = std::min(x_min, x);
    x_max = std::max(x_max, x);
    y_min = std::min(y_min, y);
    y_max = std::max(y_max, y);
  }
  return square_box(x_min, y_min, x_max, y_max, padding_px);
}

void crop_around_keypoints(const cv::Mat& depth_in, cv::Point origin_px,
                           const std::vector<Eigen::Vector2d>& keypoints,
                           const KeypointCropOptions& o, CropResult* result) {
  TT_CHECK(result != nullptr);
  validate_keypoint_crop(o);
  cv::Mat1f converted;
  const cv::Mat1f& depth = depth_as_float(depth_in, "crop_around_keypoints", &converted);
  const float max_depth = o.max_depth_mm > 0.0 ? static_cast<float>(o.max_depth_mm)
                                               : std::numeric_limits<float>::max();
  result->found = false;
  result->failure.clear();
  result->geometry.output_size_px = o.output_size_px;
  result->geometry.box = keypoint_crop_box(keypoints, o.padding_px);
  result->seed_px = cv::Point(0, 0);

  // Mean foreground depth over the box's pixels inside the image.
  const CropBox& box = result->geometry.box;
  const cv::Rect box_in_image = cv::Rect(box.x_px - origin_px.x, box.y_px - origin_px.y, box.size_px,
                                         box.size_px) & cv::Rect(0, 0, depth.cols, depth.rows);
  double sum_mm = 0.0;
  int count = 0;
  for (int r = box_in_image.y; r < box_in_image.y + box_in_image.height; ++r) {
    const float* row = depth.ptr<float>(r);
    for (int c = box_in_image.x; c < box_in_image.x + box_in_image.width; ++c)
      if (row[c] > 0.0f && row[c] <= max_depth) {
        sum_mm += row[c];
        ++count;
      }
  }
  result->hand_pixels = count;
  result->keypoints_crop_px.resize(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i)
    result->keypoints_crop_px[i] = result->geometry.frame_to_crop_px(keypoints[i]);
  if (count == 0) {
    result->image.create(o.output_size_px, o.output_size_px);
    result->image.setTo(1.0f);
    result->failure = str("no depth reading inside the keypoint box ", box.size_px, " px at (",
                          box.x_px, ", ", box.y_px, ") of ", frame_description(depth, origin_px));
    return;
  }
  result->found = true;
  result->window.centre_mm = sum_mm / count;
  result->window.half_range_mm = 0.5 * o.cube_size_mm;
  sample_crop(depth, origin_px, result->geometry, result->window,
              [&](float d, int, int) { return d <= max_depth; }, &result->image);
}

CropResult crop_around_keypoints(const cv::Mat& depth_mm, const std::vector<Eigen::Vector2d>& keypoints,
                                 const KeypointCropOptions& options, cv::Point origin_px) {
  CropResult result;
  crop_around_keypoints(depth_mm, origin_px, keypoints, options, &result);
  return result;
}

Camera keypoint_crop_camera(const Camera& frame_camera, const CropBox& box, int n) {
  if (box.size_px <= 0 || n <= 0)
    throw Error(str("keypoint_crop_camera: box size ", box.size_px, " px and output size ", n,
                    " px must be > 0"));
  // Crop coordinate j = (x - box.x + 0.5) n / S - 0.5 of frame point x = fx X / Z + cx, i.e.
  // j = (fx n / S) X / Z + (cx - box.x + 0.5) n / S - 0.5: another pinhole camera.
  const double s = static_cast<double>(n) / box.size_px;
  Camera crop = frame_camera;
  CameraIntrinsics& k = crop.intrinsics;
  k.fx_px = frame_camera.intrinsics.fx_px * s;
  k.fy_px = frame_camera.intrinsics.fy_px * s;
  k.cx_px = (frame_camera.intrinsics.cx_px - box.x_px + 0.5) * s - 0.5;
  k.cy_px = (frame_camera.intrinsics.cy_px - box.y_px + 0.5) * s - 0.5;
  k.width_px = k.height_px = n;
  return crop;
}

void crop_keypoint_render(const cv::Mat1f& depth, const CropBox& box, const CameraIntrinsics& frame,
                          const std::vector<Eigen::Vector2d>& keypoints,
                          const KeypointCropOptions& o, CropResult* result) {
  TT_CHECK(result != nullptr);
  validate_keypoint_crop(o);
  const int n = o.output_size_px;
  if (depth.rows != n || depth.cols != n)
    throw Error(str("crop_keypoint_render: expected the ", n, "x", n, " render of the crop camera, "
                    "found ", depth.cols, "x", depth.rows));
  if (box.size_px <= 0) throw Error(str("crop_keypoint_render: box size ", box.size_px, " px must be > 0"));
  const float max_depth = o.max_depth_mm > 0.0 ? static_cast<float>(o.max_depth_mm)
                                               : std::numeric_limits<float>::max();
  result->found = false;
  result->failure.clear();
  result->geometry.output_size_px = n;
  result->geometry.box = box;
  result->seed_px = cv::Point(0, 0);
  result->keypoints_crop_px.resize(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i)
    result->keypoints_crop_px[i] = result->geometry.frame_to_crop_px(keypoints[i]);

  // Crop rows/columns whose frame pixel (as crop_around_keypoints reads it) is in the frame.
  auto first_inside = [&](int origin, int limit, int* end) {
    int begin = n;
    *end = 0;
    for (int j = 0; j < n; ++j) {
      const int x = origin + source_offset(j, box.size_px, n);
      if (x >= 0 && x < limit) {
        begin = std::min(begin, j);
        *end = j + 1;
      }
    }
    return begin;
  };
  int c_end = 0, r_end = 0;
  const int c_begin = first_inside(box.x_px, frame.width_px, &c_end);
  const int r_begin = first_inside(box.y_px, frame.height_px, &r_end);

  double sum_mm = 0.0;
  int count = 0;
  for (int r = r_begin; r < r_end; ++r) {
    const float* row = depth.ptr<float>(r);
    for (int c = c_begin; c < c_end; ++c)
      if (row[c] > 0.0f && row[c] <= max_depth) {
        sum_mm += row[c];
        ++count;
      }
  }
  result->hand_pixels = count;
  result->image.create(n, n);
  result->image.setTo(1.0f);
  if (count == 0) {
    result->failure = str("no depth reading inside the keypoint box ", box.size_px, " px at (",
                          box.x_px, ", ", box.y_px, ") of the ", n, "x", n, " crop render");
    return;
  }
  result->found = true;
  result->window.centre_mm = sum_mm / count;
  result->window.half_range_mm = 0.5 * o.cube_size_mm;
  const float lo = static_cast<float>(result->window.centre_mm - result->window.half_range_mm);
  const float hi = static_cast<float>(result->window.centre_mm + result->window.half_range_mm);
  const double inv_half = 1.0 / result->window.half_range_mm;
  for (int r = r_begin; r < r_end; ++r) {
    const float* row = depth.ptr<float>(r);
    float* out = result->image.ptr<float>(r);
    for (int c = c_begin; c < c_end; ++c) {
      const float d = row[c];
      if (!(d > 0.0f) || !std::isfinite(d) || d < lo || d > hi || d > max_depth) continue;
      out[c] = static_cast<float>(std::clamp((d - result->window.centre_mm) * inv_half, -1.0, 1.0));
    }
  }
}

std::vector<Eigen::Vector2d> project_keypoints_px(const Camera& camera,
                                                  const std::vector<Eigen::Vector3d>& points_world_m) {
  validate_camera(camera, "project_keypoints_px camera");
  std::vector<Eigen::Vector2d> out;
  out.reserve(points_world_m.size());
  for (size_t i = 0; i < points_world_m.size(); ++i) {
    double z = 0.0;
    out.push_back(project_world_px(camera, points_world_m[i], &z));
    if (!(z > 0.0))
      throw Error(str("project_keypoints_px: keypoint ", i, " at (", points_world_m[i].transpose(),
                      ") is not in front of the camera (z = ", z, " m)"));
  }
  return out;
}

}  // namespace transteleop
