# A generalisation test set (docs/evaluation.md): 1,000 test pairs from another seed and a shifted
# distribution: wrist ranges and camera-mount jitter wider than the training data's
# (dataset/pose_sampler.h defaults), hand scales at the small end of the range.
#   transteleop dataset generate --config configs/dataset/shifted_small_hands.yaml --out D
seed: 101
num_shards: 4
samples_per_shard: 250
split:
  fractions: {train: 0, val: 0, test: 1}
max_attempts: 20
deflate_level: 1

robot:
  model: builtin:shadow_e_right
  mapping: ../robots/shadow_e_right.yaml   # relative to this file
  primitive_segments: 8
  render_at_crop_resolution: true

human:
  cull_back_faces: false  # the wider wrist ranges may show the wrist from the hand's side
  forearm: {enabled: true}  # the default sizes (render/forearm.h)

pose_sampler:
  wrist: {flexion_rad: [-0.8, 0.8], deviation_rad: [-0.4, 0.4], roll_rad: [-0.5, 0.5]}
  scale: [0.85, 0.88]
  camera:
    jitter: {distance_m: 0.06, elevation_rad: 0.25, azimuth_rad: 0.25, roll_rad: 0.18, target_m: 0.015}
retarget: {}
sensor_noise: {enabled: true}
human_crop: {}
robot_crop: {}
