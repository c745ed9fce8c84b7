// The network's input crop (docs/paper_facts.md section 4, the release's): find the hand, cut a square
// box around it, keep a 250 mm depth cube around the mean hand depth, resize to 96x96 and map
// depth to [-1, 1] (near -1, far +1), background and everything outside the cube +1.
//
//   crop_hand            the human image (real SR300 frames at run time, renders in the dataset):
//                        the hand is the nearest connected blob of depth, cut at the wrist from
//                        the forearm (below); this file, which the runtime needs;
//   crop_around_keypoints the robot image: the box comes from known keypoints (their pixel
//                        projections), and their crop pixel coordinates come back; the dataset's
//                        only, in render/keypoint_crop.h.
//
// Inputs are a depth image in mm (CV_32FC1, or CV_16UC1 as the camera gives it; 0 = no reading)
// that is either the whole sensor frame or a window of it whose top-left pixel is origin_px in
// the frame: everything outside the given image counts as background. A window render holding
// the whole hand (plus a margin of one pixel) therefore crops exactly like the full frame.
//
// The forearm cut. The camera is fixed to the operator's forearm, so the forearm enters the image
// from one side (below the hand: forearm_direction_rad) and the blob grown from the nearest reading
// holds the hand and the visible forearm. Along that direction, every row t of the blob (pixels
// with floor(x cos a + y sin a) = t, frame coordinates) has a width W(t) = the sum of its depths
// (its metric width times the focal length), smoothed over 5 rows. The wrist is the narrowest
// neck: a row t whose forearm side (the next max(3, N / 2) rows, N = its pixel count) is nowhere
// narrower than 0.9 W(t), and whose hand side (the 2 N rows before it) widens to wrist_widening
// W(t) (the palm: about 1.6 times the wrist). The cut lies wrist_margin N rows beyond the
// narrowest neck (the hand's skin reaches past the wrist's narrowest section). A blob without a
// neck (a hand alone) is kept whole; otherwise the blob's pixels beyond the cut are the forearm,
// out of the hand's box and mean depth. Either way every reading beyond the cut (or beyond the
// hand's last row) is background in the crop, also when keep_only_hand is false, so a forearm
// that the hand occludes at the wrist (a separate blob) does not enter the crop either. A real
// forearm camera's frame meets the same assumptions: the forearm is a band at least half as long
// as it is wide leaving the hand on the side away from the fingers, and the palm is wider than
// the wrist. A finger is no neck: what lies distal of it is not wider.
//
// Resampling is nearest neighbour: crop pixel (i, j) takes the frame pixel that contains the
// crop pixel's centre, frame (x, y) = box.x + floor((j + 0.5) * box.size / 96), same for rows, so no
// crop pixel ever blends hand and background (area or linear interpolation would invent depths
// between the hand and the +1 background at every silhouette edge).
//
// Coordinates: OpenCV pixel convention (camera.h); crop pixel centre (j, i) is frame point
//   x = box.x - 0.5 + (j + 0.5) * box.size / n,   y likewise,   n = output size,
// and frame_to_crop_px inverts it (continuous, so a keypoint keeps its sub-pixel position).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "render/camera.h"

namespace transteleop {

// A square in frame pixels: pixels x_px .. x_px + size_px - 1 (same for y). May extend beyond the
// frame (the outside reads as background).
struct CropBox {
  int x_px = 0, y_px = 0, size_px = 0;
};

// The depth cube: normalized = (depth - centre_mm) / half_range_mm, inside [-1, 1].
struct DepthWindow {
  double centre_mm = 0.0;
  double half_range_mm = 125.0;
  double to_mm(double normalized) const { return centre_mm + half_range_mm * normalized; }
};

struct CropGeometry {
  CropBox box;
  int output_size_px = 96;
  Eigen::Vector2d crop_to_frame_px(const Eigen::Vector2d& crop_px) const;
  Eigen::Vector2d frame_to_crop_px(const Eigen::Vector2d& frame_px) const;
};

struct CropResult {
  bool found = false;
  std::string failure;  // when !found: why, naming the frame size
  cv::Mat1f image;      // (n, n) in [-1, 1], background +1
  CropGeometry geometry;
  DepthWindow window;
  int hand_pixels = 0;      // pixels of the segmented hand (crop_hand) or foreground in the box
  int forearm_pixels = 0;   // crop_hand: the blob's pixels beyond the wrist (0: no wrist found)
  cv::Point seed_px{0, 0};  // crop_hand: the nearest pixel the hand was grown from (frame coords)
  std::vector<Eigen::Vector2d> keypoints_crop_px;  // crop_around_keypoints: (K) crop pixels
};

struct HandCropOptions {
  int output_size_px = 96;
  double max_depth_mm = 450.0;   // readings beyond are dropped (the release's demo)
  double cube_size_mm = 250.0;   // depth window = mean hand depth +- cube / 2
  int padding_px = 10;           // around the hand's bounding box, before making it square
  // Segmentation: region growing from the nearest reading over 8-neighbours whose depths differ by
  // less than segment_gap_mm, never further than segment_extent_mm behind the seed.
  double segment_gap_mm = 20.0;
  double segment_extent_mm = 250.0;
  int min_hand_pixels = 100;  // a smaller blob is a speck of noise: try the next nearest reading
  int max_seeds = 16;         // blobs tried before giving up
  // The forearm cut (see above): on by default; the direction from the hand to the forearm in the
  // image (0 = +x, pi/2 = +y, down: the forearm camera shows the fingers up, camera.h), and how
  // much wider than the wrist the palm must get.
  bool cut_forearm = true;
  double forearm_direction_rad = 1.5707963267948966;
  double wrist_widening = 1.3;
  double wrist_margin = 0.15;  // the cut lies this many neck widths beyond the neck
  // false (the release): every reading inside the depth cube and the box is kept;
  // true: only the segmented hand's pixels, the rest is background.
  bool keep_only_hand = false;
};

// Throws Error naming the field for non-positive sizes, negative padding, non-finite values.
void validate_hand_crop(const HandCropOptions& options);

// Reusable buffers, so a real-time caller allocates nothing per frame after the first.
struct CropScratch {
  cv::Mat1f depth_mm;         // CV_16U input converted
  cv::Mat1i label;                  // (rows + 2, cols + 2) blob id per pixel, padded by 1
  std::vector<float> padded_depth;  // the depth at the same padded indices
  std::vector<int> queue;           // region-growing frontier (padded indices)
  std::vector<double> profile_width, profile_count;  // the forearm cut's width profile, per row
  std::vector<double> profile_smooth_width, profile_smooth_count;
};

// Finds and crops the hand. A frame without a hand (no reading in range, only specks) is not an
// error: result->found = false and result->failure says why. An empty image or one that is not
// CV_32FC1 / CV_16UC1 throws Error (saying what it found).
void crop_hand(const cv::Mat& depth_mm, cv::Point origin_px, const HandCropOptions& options,
               CropResult* result, CropScratch* scratch = nullptr);
CropResult crop_hand(const cv::Mat& depth_mm, const HandCropOptions& options = {},
                     cv::Point origin_px = {0, 0});

}  // namespace transteleop
