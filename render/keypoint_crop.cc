#include "render/keypoint_crop.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "render/crop_sampling.h"

namespace transteleop {

using namespace crop_sampling;

void validate_keypoint_crop(const KeypointCropOptions& o) {
  const char* what = "KeypointCropOptions";
  if (o.output_size_px <= 0) throw Error(str(what, ": output_size_px must be > 0, found ", o.output_size_px));
  if (!finite_positive(o.cube_size_mm)) throw Error(str(what, ": cube_size_mm must be finite and > 0, found ", o.cube_size_mm));
  if (o.padding_px < 0) throw Error(str(what, ": padding_px must be >= 0, found ", o.padding_px));
  if (!std::isfinite(o.max_depth_mm) || o.max_depth_mm < 0.0)
    throw Error(str(what, ": max_depth_mm must be finite and >= 0 (0 = no limit), found ", o.max_depth_mm));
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
