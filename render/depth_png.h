// Depth images on disk and for people: 16-bit PNG depth in millimetres (the SR300 / ROS 16UC1
// format), false-colour 8-bit views of depth frames and of normalized crops, and contact sheets
// that tile many views into one picture.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace transteleop {

// Writes depth (mm, float) as a single-channel 16-bit PNG: whole millimetres, rounded, saturated
// at 65535, background (0, negative, non-finite) 0. Throws Error naming the path when the image is
// empty or the file cannot be written.
void write_depth_png_mm(const std::string& path, const cv::Mat1f& depth_mm);
void write_depth_png_u16(const std::string& path, const cv::Mat_<uint16_t>& depth_u16_mm);

// Reads a 16-bit single-channel PNG (mm). Throws Error naming the path when the file is missing,
// unreadable, or not 16-bit single-channel (saying what it found).
cv::Mat_<uint16_t> read_depth_png_u16(const std::string& path);
cv::Mat1f read_depth_png_mm(const std::string& path);

// False-colour view of a depth frame: depth mapped linearly from near_mm (red end of the turbo
// colour map) to far_mm (blue end), background (<= 0 or non-finite) black. With near_mm = far_mm = 0
// the range is the image's own foreground min..max. (rows, cols) BGR.
cv::Mat3b false_colour_depth(const cv::Mat1f& depth_mm, double near_mm = 0.0, double far_mm = 0.0);

// False-colour view of a normalized crop (values in [-1, 1], background +1): -1 red ... just below
// +1 blue, exactly +1 (background) black.
cv::Mat3b false_colour_crop(const cv::Mat1f& crop);

// Tiles images (each BGR; all resized with nearest-neighbour to tile_size) row-major into a grid
// of `columns`, separated by gap_px of dark grey; captions (optional, one per image or empty)
// are drawn in the top-left corner of their tile. Throws Error for no images or columns < 1.
cv::Mat3b contact_sheet(const std::vector<cv::Mat3b>& images, int columns, cv::Size tile_size,
                        const std::vector<std::string>& captions = {}, int gap_px = 2);

// Writes any 8-bit (1 or 3 channel) or 16-bit image as PNG; throws Error naming the path on
// failure.
void write_png(const std::string& path, const cv::Mat& image);

}  // namespace transteleop
