# transteleop render --config configs/render/default.yaml
# The built-in defaults, spelled out (render/render_config.h). Angles in rad, lengths in m/mm/px
# as the key names say. Unknown keys are rejected with the closest valid key.
forearm_camera:            # the camera holder on the operator's forearm (render/camera.h)
  target_wrist_m: [0.0, 0.01, 0.07]
  distance_m: 0.35
  elevation_rad: 1.0472
  azimuth_rad: 0.0
  roll_rad: 0.0
sensor_noise:              # SR300-like noise on the human image only (render/sensor_noise.h)
  enabled: true
  sigma_min_mm: 0.3
  sigma_quadratic_mm_per_m2: 4.0
  quantization_mm: 1.0
  edge_dropout_probability: 0.5
  grazing_dropout_probability: 0.5
  holes_mean: 1.5
human_crop:                # the release's crop (render/hand_crop.h)
  output_size_px: 96
  max_depth_mm: 450
  cube_size_mm: 250
  padding_px: 10
robot_crop:                # crop around the projected robot keypoints
  output_size_px: 96
  cube_size_mm: 250
  padding_px: 10
