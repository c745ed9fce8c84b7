# The accuracy run's dataset (docs/results/compact_20k.md): the demo config at 20,000 pairs in 80
# shards (60 train, 10 val, 10 test), seed 7. The schema and every key: docs/dataset.md.
#   transteleop dataset generate --config configs/dataset/demo_20k.yaml --out out/dataset/demo_20k
seed: 7
num_shards: 80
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
