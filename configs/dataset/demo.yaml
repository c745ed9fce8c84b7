# A small paired dataset: 2,000 pairs in 8 shards (6 train, 1 val, 1 test), for the README's main
# job and for CI. The schema and every key: docs/dataset.md.
#   transteleop dataset generate --config configs/dataset/demo.yaml --out out/dataset/demo
seed: 1
num_shards: 8
samples_per_shard: 250
split:
  fractions: {train: 0.75, val: 0.125, test: 0.125}
max_attempts: 20
deflate_level: 1     # 1: 17.5 KB/pair; 4: 17.0 KB/pair and 1.4x slower to write (bench/dataset)

robot:
  model: builtin:shadow_e_right
  mapping: ../robots/shadow_e_right.yaml   # relative to this file
  # The robot image: 8 segments around each primitive (a ninth of the default 24's triangles;
  # < 0.3 crop px from the round shape) rendered directly at the 96x96 crop resolution through
  # the keypoint box (docs/performance.md: what both change in the crop, and the speed-up).
  primitive_segments: 8
  render_at_crop_resolution: true

human:
  cull_back_faces: true   # the forearm camera never sees into the open wrist (docs/performance.md)
  # The operator's forearm under the hand, rigid with the forearm camera (render/forearm.h; the
  # sizes of an adult forearm at hand scale 1, scaled with the hand: docs/dataset.md).
  forearm: {enabled: true, length_m: 0.25, wrist_width_m: 0.050, wrist_thickness_m: 0.036,
            elbow_width_m: 0.075, elbow_thickness_m: 0.060, dome_m: 0.020}

pose_sampler: {}   # defaults: all prototypes, noise and ranges of dataset/pose_sampler.h
retarget: {}       # defaults of dataset/retargeter.h (reject_tip_error_mm: 15)
sensor_noise: {enabled: true}
human_crop: {}
robot_crop: {}
