#include "render/render_config.h"

#include <vector>

namespace transteleop {

ForearmCameraMount read_forearm_camera_mount(ConfigReader s) {
  ForearmCameraMount m;
  const Eigen::Vector3d& t = m.target_wrist_m;
  const std::vector<double> target =
      s.get<std::vector<double>>("target_wrist_m", {t.x(), t.y(), t.z()});
  if (target.size() != 3)
    throw Error(str(s.where(), ": key 'target_wrist_m' expects 3 numbers [x, y, z] in metres, found ",
                    target.size()));
  m.target_wrist_m = Eigen::Vector3d(target[0], target[1], target[2]);
  m.distance_m = s.get("distance_m", m.distance_m);
  m.elevation_rad = s.get("elevation_rad", m.elevation_rad);
  m.azimuth_rad = s.get("azimuth_rad", m.azimuth_rad);
  m.roll_rad = s.get("roll_rad", m.roll_rad);
  s.finish();
  s.check([&] { validate_mount(m); });
  return m;
}

SensorNoiseOptions read_sensor_noise_options(ConfigReader s, bool* enabled) {
  SensorNoiseOptions o;
  const bool on = s.get("enabled", true);
  if (enabled) *enabled = on;
  o.sigma_min_mm = s.get("sigma_min_mm", o.sigma_min_mm);
  o.sigma_quadratic_mm_per_m2 = s.get("sigma_quadratic_mm_per_m2", o.sigma_quadratic_mm_per_m2);
  o.quantization_mm = s.get("quantization_mm", o.quantization_mm);
  o.quantization_quadratic_mm_per_m2 =
      s.get("quantization_quadratic_mm_per_m2", o.quantization_quadratic_mm_per_m2);
  o.edge_gap_mm = s.get("edge_gap_mm", o.edge_gap_mm);
  o.edge_band_px = s.get("edge_band_px", o.edge_band_px);
  o.edge_dropout_probability = s.get("edge_dropout_probability", o.edge_dropout_probability);
  o.grazing_angle_rad = s.get("grazing_angle_rad", o.grazing_angle_rad);
  o.grazing_dropout_probability =
      s.get("grazing_dropout_probability", o.grazing_dropout_probability);
  o.holes_mean = s.get("holes_mean", o.holes_mean);
  o.hole_radius_min_px = s.get("hole_radius_min_px", o.hole_radius_min_px);
  o.hole_radius_max_px = s.get("hole_radius_max_px", o.hole_radius_max_px);
  s.finish();
  s.check([&] { validate_sensor_noise(o); });
  return o;
}

HandCropOptions read_hand_crop_options(ConfigReader s) {
  HandCropOptions o;
  o.output_size_px = s.get("output_size_px", o.output_size_px);
  o.max_depth_mm = s.get("max_depth_mm", o.max_depth_mm);
  o.cube_size_mm = s.get("cube_size_mm", o.cube_size_mm);
  o.padding_px = s.get("padding_px", o.padding_px);
  o.segment_gap_mm = s.get("segment_gap_mm", o.segment_gap_mm);
  o.segment_extent_mm = s.get("segment_extent_mm", o.segment_extent_mm);
  o.min_hand_pixels = s.get("min_hand_pixels", o.min_hand_pixels);
  o.max_seeds = s.get("max_seeds", o.max_seeds);
  o.keep_only_hand = s.get("keep_only_hand", o.keep_only_hand);
  o.cut_forearm = s.get("cut_forearm", o.cut_forearm);
  o.forearm_direction_rad = s.get("forearm_direction_rad", o.forearm_direction_rad);
  o.wrist_widening = s.get("wrist_widening", o.wrist_widening);
  o.wrist_margin = s.get("wrist_margin", o.wrist_margin);
  s.finish();
  s.check([&] { validate_hand_crop(o); });
  return o;
}

KeypointCropOptions read_keypoint_crop_options(ConfigReader s) {
  KeypointCropOptions o;
  o.output_size_px = s.get("output_size_px", o.output_size_px);
  o.cube_size_mm = s.get("cube_size_mm", o.cube_size_mm);
  o.padding_px = s.get("padding_px", o.padding_px);
  o.max_depth_mm = s.get("max_depth_mm", o.max_depth_mm);
  s.finish();
  s.check([&] { validate_keypoint_crop(o); });
  return o;
}

RenderConfig read_render_config(ConfigReader root) {
  RenderConfig c;
  c.forearm_camera = read_forearm_camera_mount(root.section("forearm_camera"));
  c.sensor_noise = read_sensor_noise_options(root.section("sensor_noise"), &c.sensor_noise_enabled);
  c.human_crop = read_hand_crop_options(root.section("human_crop"));
  c.robot_crop = read_keypoint_crop_options(root.section("robot_crop"));
  root.finish();
  return c;
}

}  // namespace transteleop
