// The robot image's crop (the dataset's; render/hand_crop.h has the conventions, the result type
// and the human crop): the box comes from known keypoints (their pixel projections), and their
// crop pixel coordinates come back.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "render/camera.h"
#include "render/hand_crop.h"

namespace transteleop {

struct KeypointCropOptions {
  int output_size_px = 96;
  double cube_size_mm = 250.0;  // window = mean foreground depth inside the box +- cube / 2
  int padding_px = 10;
  double max_depth_mm = 0.0;  // > 0: readings beyond are dropped; 0: keep all
};

// Throws Error naming the field for non-positive sizes, negative padding, non-finite values.
void validate_keypoint_crop(const KeypointCropOptions& options);

// The square box crop_around_keypoints uses: the pixels containing the keypoints, padded, made
// square (centred). Useful to choose a render window before rendering. Throws Error for no
// keypoints or non-finite ones.
CropBox keypoint_crop_box(const std::vector<Eigen::Vector2d>& keypoints_frame_px, int padding_px);

// Crops around known keypoints (frame pixel coordinates). found = false (with the reason) when the
// box holds no reading; result->keypoints_crop_px holds the keypoints in crop pixels.
void crop_around_keypoints(const cv::Mat& depth_mm, cv::Point origin_px,
                           const std::vector<Eigen::Vector2d>& keypoints_frame_px,
                           const KeypointCropOptions& options, CropResult* result);
CropResult crop_around_keypoints(const cv::Mat& depth_mm,
                                 const std::vector<Eigen::Vector2d>& keypoints_frame_px,
                                 const KeypointCropOptions& options = {},
                                 cv::Point origin_px = {0, 0});
// The keypoint crop rendered directly, at crop cost (the dataset's robot renders): instead of
// rendering the box at sensor resolution and resampling it, render the scene with
// keypoint_crop_camera(camera, box, n), whose n x n image pixel (i, j) looks along the ray
// through crop pixel centre (j, i) of the box (the frame point CropGeometry::crop_to_frame_px:
// focal lengths scaled by n / box.size, principal point moved so the box's corner is the image's),
// then crop that render with crop_keypoint_render. Against crop_around_keypoints on a
// sensor-resolution render this differs in two ways only (tests/render/hand_crop_test.cc and
// docs/performance.md measure it on the built-in Shadow hand):
//  - a crop pixel takes the depth at its own centre, not at the centre of the frame pixel that
//    contains it (at most 0.5 frame px away, i.e. under half a crop pixel for boxes larger than
//    96 px): silhouette pixels can flip and sloped surfaces read slightly different depths;
//  - the depth window's centre is the mean over the crop's foreground samples, not over every
//    frame pixel of the box (the same area, sampled coarser).
// Crop pixels whose frame pixel (the one crop_around_keypoints would read) is outside the sensor
// frame are background, as there. hand_pixels counts foreground crop samples.
Camera keypoint_crop_camera(const Camera& frame_camera, const CropBox& box, int output_size_px);
// depth_crop_mm: the (n, n) render of keypoint_crop_camera(camera-with-`frame`, box, n), mm,
// background 0. Throws Error for a size that is not (n, n) or a box of non-positive size.
void crop_keypoint_render(const cv::Mat1f& depth_crop_mm, const CropBox& box,
                          const CameraIntrinsics& frame,
                          const std::vector<Eigen::Vector2d>& keypoints_frame_px,
                          const KeypointCropOptions& options, CropResult* result);

// Projects world points with the camera first (points behind the camera throw Error).
std::vector<Eigen::Vector2d> project_keypoints_px(const Camera& camera,
                                                  const std::vector<Eigen::Vector3d>& points_world_m);

}  // namespace transteleop
