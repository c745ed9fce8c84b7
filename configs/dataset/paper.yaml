# The paper-size paired dataset: 400,000 pairs (as TeachNet's, used by Transteleop) in 400 shards
# of 1,000 pairs: 360 train, 20 val, 20 test shards. Spread it over a cluster with --shards
# (docs/dataset.md has Slurm and GNU parallel examples); each shard is a pure function of this
# file and its index.
#   transteleop dataset generate --config configs/dataset/paper.yaml --out D --shards 0:100
seed: 2020
num_shards: 400
samples_per_shard: 1000
split:
  fractions: {train: 0.9, val: 0.05, test: 0.05}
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

pose_sampler: {}
retarget: {}
sensor_noise: {enabled: true}
human_crop: {}
robot_crop: {}
