#include "render/depth_png.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/depth_renderer.h"

namespace transteleop {

void write_png(const std::string& path, const cv::Mat& image) {
  if (image.empty()) throw Error(str("write_png '", path, "': the image is empty"));
  bool ok = false;
  try {
    ok = cv::imwrite(path, image);
  } catch (const cv::Exception& e) {
    throw Error(str("write_png '", path, "': OpenCV failed: ", e.what()));
  }
  if (!ok)
    throw Error(str("write_png '", path, "': cannot write the file (does the directory exist and is "
                    "it writable?)"));
}

void write_depth_png_u16(const std::string& path, const cv::Mat_<uint16_t>& depth_u16_mm) {
  write_png(path, depth_u16_mm);
}

void write_depth_png_mm(const std::string& path, const cv::Mat1f& depth_mm) {
  if (depth_mm.empty()) throw Error(str("write_depth_png_mm '", path, "': the depth image is empty"));
  write_png(path, depth_mm_to_u16(depth_mm));
}

cv::Mat_<uint16_t> read_depth_png_u16(const std::string& path) {
  if (!std::filesystem::exists(path))
    throw Error(str("read_depth_png_u16: no file '", path, "'"));
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty())
    throw Error(str("read_depth_png_u16 '", path, "': not a readable image"));
  if (image.type() != CV_16UC1)
    throw Error(str("read_depth_png_u16 '", path, "': expected a 16-bit single-channel depth PNG, "
                    "found ", image.channels(), " channel(s) of ", image.elemSize1() * 8, "-bit"));
  return image;
}

cv::Mat1f read_depth_png_mm(const std::string& path) {
  return depth_u16_to_mm(read_depth_png_u16(path));
}

namespace {

// Turbo colour of t in [0, 1] (0 = dark blue ... 1 = dark red) via OpenCV's colour map.
cv::Mat3b turbo_lut() {
  cv::Mat1b ramp(1, 256);
  for (int i = 0; i < 256; ++i) ramp(0, i) = static_cast<uchar>(i);
  cv::Mat3b lut;
  cv::applyColorMap(ramp, lut, cv::COLORMAP_TURBO);
  return lut;
}

}  // namespace

cv::Mat3b false_colour_depth(const cv::Mat1f& depth_mm, double near_mm, double far_mm) {
  if (near_mm == 0.0 && far_mm == 0.0) {
    near_mm = std::numeric_limits<double>::infinity();
    far_mm = -near_mm;
    for (int r = 0; r < depth_mm.rows; ++r)
      for (int c = 0; c < depth_mm.cols; ++c) {
        const float d = depth_mm(r, c);
        if (std::isfinite(d) && d > 0) {
          near_mm = std::min<double>(near_mm, d);
          far_mm = std::max<double>(far_mm, d);
        }
      }
  }
  const double span = far_mm > near_mm ? far_mm - near_mm : 1.0;
  const cv::Mat3b lut = turbo_lut();
  cv::Mat3b out(depth_mm.size(), cv::Vec3b(0, 0, 0));
  for (int r = 0; r < depth_mm.rows; ++r)
    for (int c = 0; c < depth_mm.cols; ++c) {
      const float d = depth_mm(r, c);
      if (!(std::isfinite(d) && d > 0)) continue;
      const double t = std::clamp((d - near_mm) / span, 0.0, 1.0);
      // Near = red end (255), far = blue end (0).
      out(r, c) = lut(0, static_cast<int>(std::lround(255.0 * (1.0 - t))));
    }
  return out;
}

cv::Mat3b false_colour_crop(const cv::Mat1f& crop) {
  const cv::Mat3b lut = turbo_lut();
  cv::Mat3b out(crop.size(), cv::Vec3b(0, 0, 0));
  for (int r = 0; r < crop.rows; ++r)
    for (int c = 0; c < crop.cols; ++c) {
      const float v = crop(r, c);
      if (!(std::isfinite(v) && v < 1.0f)) continue;  // background
      const double t = std::clamp((v + 1.0) / 2.0, 0.0, 1.0);
      out(r, c) = lut(0, static_cast<int>(std::lround(255.0 * (1.0 - t))));
    }
  return out;
}

cv::Mat3b contact_sheet(const std::vector<cv::Mat3b>& images, int columns, cv::Size tile_size,
                        const std::vector<std::string>& captions, int gap_px) {
  if (images.empty()) throw Error("contact_sheet: no images to tile");
  if (columns < 1) throw Error(str("contact_sheet: columns must be >= 1, found ", columns));
  if (tile_size.width < 1 || tile_size.height < 1)
    throw Error(str("contact_sheet: tile size must be positive, found ", tile_size.width, "x",
                    tile_size.height));
  if (!captions.empty() && captions.size() != images.size())
    throw Error(str("contact_sheet: ", captions.size(), " captions for ", images.size(), " images"));
  gap_px = std::max(0, gap_px);
  const int n = static_cast<int>(images.size());
  const int cols = std::min(columns, n);
  const int rows = (n + cols - 1) / cols;
  cv::Mat3b sheet(rows * tile_size.height + (rows + 1) * gap_px,
                  cols * tile_size.width + (cols + 1) * gap_px, cv::Vec3b(48, 48, 48));
  for (int i = 0; i < n; ++i) {
    if (images[i].empty()) throw Error(str("contact_sheet: image ", i, " is empty"));
    cv::Mat3b tile;
    cv::resize(images[i], tile, tile_size, 0, 0, cv::INTER_NEAREST);
    const int x = gap_px + (i % cols) * (tile_size.width + gap_px);
    const int y = gap_px + (i / cols) * (tile_size.height + gap_px);
    tile.copyTo(sheet(cv::Rect(x, y, tile_size.width, tile_size.height)));
    if (!captions.empty() && !captions[i].empty())
      cv::putText(sheet, captions[i], {x + 3, y + 13}, cv::FONT_HERSHEY_PLAIN, 0.9,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return sheet;
}

}  // namespace transteleop
