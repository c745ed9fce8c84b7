// A depth-sensor noise model for rendered human-hand images (SR300-like structured light), so the
// network trained on renders sees the artefacts of the real camera. The robot image stays clean.
//
// Applied to a clean render, in this order (every random draw comes from the caller's generator,
// in raster order over the foreground, so a seed fixes the bytes):
//  1. edge and grazing masks from the clean depth:
//     - edge: a discontinuity pixel is a foreground pixel with a 4-neighbour that is background or
//       more than edge_gap_mm away in depth (neighbours outside the image are ignored, not taken
//       as background); the edge band is the foreground within Chebyshev distance
//       edge_band_px - 1 of a discontinuity pixel (1: the discontinuity pixels only, 0: none);
//     - grazing: the surface normal (from central differences of the back-projected depth) is more
//       than grazing_angle_rad away from the viewing ray;
//  2. Gaussian depth noise, sigma(z) = sigma_min_mm + sigma_quadratic_mm_per_m2 * z_m^2
//     (structured-light / stereo depth error grows with the square of the distance);
//  3. quantization: first (if quantization_quadratic_mm_per_m2 > 0) to a fixed grid in inverse depth, the
//     disparity quantization of a triangulating sensor, whose depth step grows as
//     quantization_quadratic_mm_per_m2 * z_m^2; then to multiples of quantization_mm (the SR300 reports
//     whole millimetres);
//  4. dropout (set to 0): edge pixels with edge_dropout_probability, grazing pixels with
//     grazing_dropout_probability;
//  5. random holes: a Poisson(holes_mean) number of discs, each centred on a uniformly chosen
//     foreground pixel, radius uniform in [hole_radius_min_px, hole_radius_max_px], set to 0.
// Random numbers: the raw 64-bit outputs of std::mt19937_64 (a fully specified engine) turned into
// uniforms and (Marsaglia polar) normals here, not std::*_distribution (whose algorithms differ between
// standard libraries), so the same seed gives the same bytes with any compiler.
#pragma once

#include <opencv2/core.hpp>
#include <random>

#include "render/camera.h"

namespace transteleop {

struct SensorNoiseOptions {
  double sigma_min_mm = 0.3;
  double sigma_quadratic_mm_per_m2 = 4.0;  // sigma 0.8 mm at 0.35 m, 4.3 mm at 1 m
  double quantization_mm = 1.0;          // output step; 0 disables
  double quantization_quadratic_mm_per_m2 = 0.0;  // inverse-depth grid; 0 disables
  double edge_gap_mm = 10.0;
  int edge_band_px = 1;
  double edge_dropout_probability = 0.5;
  double grazing_angle_rad = 1.31;  // 75 deg
  double grazing_dropout_probability = 0.5;
  double holes_mean = 1.5;  // expected number of holes per image
  int hole_radius_min_px = 1;
  int hole_radius_max_px = 4;
};

// Throws Error naming the field when a value is out of range (negative sigma or step, a
// probability outside [0, 1], negative band or radius, min radius above max, non-finite values).
void validate_sensor_noise(const SensorNoiseOptions& options);

// Applies the model in place to depth_mm, a clean render (mm, background 0) of the window of the
// sensor image whose top-left pixel is origin_px (intrinsics are needed for the grazing angle).
void apply_sensor_noise(const SensorNoiseOptions& options, const CameraIntrinsics& intrinsics,
                        cv::Point origin_px, std::mt19937_64* rng, cv::Mat1f* depth_mm);
// The same with a generator seeded here.
void apply_sensor_noise(const SensorNoiseOptions& options, const CameraIntrinsics& intrinsics,
                        cv::Point origin_px, uint64_t seed, cv::Mat1f* depth_mm);

// The masks of step 1 (CV_8U, 255 = set), exposed for tests and visualisation.
void sensor_noise_masks(const SensorNoiseOptions& options, const CameraIntrinsics& intrinsics,
                        cv::Point origin_px, const cv::Mat1f& depth_mm, cv::Mat1b* edge_mask,
                        cv::Mat1b* grazing_mask);

}  // namespace transteleop
