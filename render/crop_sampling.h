// What both crops (render/hand_crop.h, render/keypoint_crop.h) share inside: input checking and
// conversion, the square box, and the nearest-neighbour sampling of the box into the crop.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

#include "core/error.h"
#include "render/hand_crop.h"

namespace transteleop::crop_sampling {


inline bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

// The float mm view of the input: CV_32FC1 as is, CV_16UC1 converted into the scratch buffer.
inline const cv::Mat1f& depth_as_float(const cv::Mat& depth, const char* what, cv::Mat1f* converted) {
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
inline CropBox square_box(int x_min, int y_min, int x_max, int y_max, int padding) {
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
inline int source_offset(int j, int size, int n) {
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

inline std::string frame_description(const cv::Mat1f& depth, cv::Point origin) {
  if (origin == cv::Point(0, 0)) return str("the ", depth.cols, "x", depth.rows, " frame");
  return str("the ", depth.cols, "x", depth.rows, " window at (", origin.x, ", ", origin.y, ")");
}

}  // namespace transteleop::crop_sampling
