// YAML sections for render/'s option structs, shared by `transteleop render`, the dataset
// generator and the runtime: each reader starts from the struct's defaults, takes the keys it
// knows (named exactly as the struct fields), validates the result and rejects unknown keys.
//
//   forearm_camera: {target_wrist_m: [0, 0.01, 0.07], distance_m: 0.35, elevation_rad: 1.05,
//                    azimuth_rad: 0, roll_rad: 0}
//   sensor_noise:   {enabled: true, sigma_min_mm: 0.3, ...}     (SensorNoiseOptions)
//   human_crop:     {output_size_px: 96, max_depth_mm: 450, ...} (HandCropOptions)
//   robot_crop:     {output_size_px: 96, cube_size_mm: 250, ...} (KeypointCropOptions)
#pragma once

#include "core/config_reader.h"
#include "render/camera.h"
#include "render/hand_crop.h"
#include "render/keypoint_crop.h"
#include "render/sensor_noise.h"

namespace transteleop {

ForearmCameraMount read_forearm_camera_mount(ConfigReader section);
// `*enabled` (if not null) receives the section's `enabled` key (default true).
SensorNoiseOptions read_sensor_noise_options(ConfigReader section, bool* enabled = nullptr);
HandCropOptions read_hand_crop_options(ConfigReader section);
KeypointCropOptions read_keypoint_crop_options(ConfigReader section);

// The whole render config of `transteleop render` (configs/render/default.yaml).
struct RenderConfig {
  ForearmCameraMount forearm_camera;
  bool sensor_noise_enabled = true;  // applies to the human image only
  SensorNoiseOptions sensor_noise;
  HandCropOptions human_crop;
  KeypointCropOptions robot_crop;
};
RenderConfig read_render_config(ConfigReader root);  // finishes root: unknown keys throw

}  // namespace transteleop
