// The dataset generator's config (configs/dataset/*.yaml; every key in docs/dataset.md):
//
//   seed: 1                       # the whole dataset is a pure function of this file
//   num_shards: 8
//   samples_per_shard: 250
//   split:                        # by shard, in shard order; exactly one of:
//     fractions: {train: 0.75, val: 0.125, test: 0.125}
//     # ranges: {train: [0, 6], val: [6, 7], test: [7, 8]}   # [begin, end) shard indices
//   max_attempts: 20              # candidates per slot before the run fails
//   deflate_level: 1              # 0..9
//   robot:
//     model: builtin:shadow_e_right   # or a URDF path
//     package_paths: []               # where package:// URIs of a URDF are found
//     mapping: ../robots/shadow_e_right.yaml   # hand_mapping.h; required
//     cull_back_faces: true       # render the robot without back faces (closed meshes only)
//     primitive_segments: 8       # tessellation of cylinders/spheres (robot_view.h)
//     render_at_crop_resolution: true   # render the 96x96 crop directly (robot_view.h)
//   human:
//     mesh: ""                    # rigged hand glTF; "" = the fetched WebXR hand of the mapping's side
//     cull_back_faces: true       # render the human hand without back faces (see below)
//     forearm: {enabled: true, length_m: 0.25, ...}   # render/forearm.h ForearmShape
//   pose_sampler: {...}           # pose_sampler.h: read_pose_sampler_config
//   retarget: {...}               # retargeter.h: read_retarget_options
//   sensor_noise: {enabled: true, ...}   # render/sensor_noise.h (the human image only)
//   human_crop: {...}             # render/hand_crop.h HandCropOptions (output_size_px must be 96)
//   robot_crop: {...}             # render/hand_crop.h KeypointCropOptions (output_size_px 96)
//
// Relative paths are relative to the config file's directory. Unknown keys are rejected with the
// closest valid key (core/config_reader.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config_reader.h"
#include "dataset/pose_sampler.h"
#include "dataset/retargeter.h"
#include "dataset/robot_view.h"
#include "dataset/shard_runner.h"
#include "render/forearm.h"
#include "render/hand_crop.h"
#include "render/keypoint_crop.h"
#include "render/sensor_noise.h"

namespace transteleop {

inline constexpr const char* kSplitNames[3] = {"train", "val", "test"};

struct DatasetConfig {
  std::string yaml_text;  // the file's text, stored in every shard (generator_config, + input_files_record)
  std::string origin;     // the file name (for messages)
  std::string base_dir;   // where relative paths start

  uint64_t seed = 1;
  int64_t num_shards = 1;
  int64_t samples_per_shard = 100;
  ShardRange split_ranges[3];  // train, val, test: a partition of [0, num_shards) in this order
  int max_attempts = 20;
  int deflate_level = 1;

  std::string robot_model = "builtin:shadow_e_right";
  std::vector<std::string> package_paths;  // resolved
  std::string mapping_path;                // resolved
  // The robot renderer skips back faces (render/depth_renderer.h): the same image for closed,
  // consistently wound meshes (the built-in hand's primitives) at about half the raster cost.
  bool robot_cull_back_faces = true;
  // Tessellation of the robot's primitives and whether the robot is rendered at crop resolution
  // (dataset/robot_view.h RobotRenderOptions: what each does to the image).
  RobotRenderOptions robot_render;  // primitive_segments, render_at_crop_resolution
  std::string human_mesh_path;             // resolved; "" = default for the mapping's side
  // The human renderer skips back faces too. This is only the same image when the forearm camera
  // cannot look into the hand mesh at the wrist: true for the sampler's default ranges, with the
  // forearm (closed, render/forearm.h) in the frame or not (tests/dataset/generator_test.cc
  // checks it on sampled hands), and about 40% cheaper to render. Turn it off for camera mounts
  // or wrist ranges that see the wrist from the hand's side.
  bool human_cull_back_faces = true;
  // The operator's forearm under the hand (render/forearm.h), rigid with the forearm camera.
  bool human_forearm = true;
  ForearmShape forearm;

  PoseSamplerConfig pose_sampler;
  RetargetOptions retarget;
  bool sensor_noise_enabled = true;
  SensorNoiseOptions sensor_noise;
  HandCropOptions human_crop;
  KeypointCropOptions robot_crop;

  int64_t total_samples() const { return num_shards * samples_per_shard; }
  // The split of shard k: "train", "val" or "test".
  const char* split_of(int64_t shard) const;
};

// A `split` section before the number of shards is known: fractions or explicit ranges.
struct SplitSpec {
  bool by_fractions = true;
  double fractions[3] = {1.0, 0.0, 0.0};  // train, val, test; sum 1
  ShardRange ranges[3];                   // train, val, test; contiguous from 0
  std::string where;                      // the section, for messages
};
// Throws Error for a section with neither or both forms, fractions outside [0, 1] or not
// summing to 1, ranges that do not follow each other from shard 0.
SplitSpec read_split_spec(ConfigReader split);
// The `robot:` section's keys for how the robot image is made: primitive_segments (>= 3, else
// Error naming the section) and render_at_crop_resolution, into *render (its values on entry
// are the defaults). Shared by the dataset config and the BigHand import config.
void read_robot_render_keys(ConfigReader& robot, RobotRenderOptions* render);

// A path from a config file, relative to the file's folder base_dir; absolute paths, "" and
// builtin:... specs stay as they are.
std::string resolve_config_path(const std::string& base_dir, const std::string& path);

// The whole `robot:` section of the dataset config and of the BigHand import config (both have
// the fields robot_model, package_paths, mapping_path, robot_cull_back_faces, robot_render):
// model, package_paths and the required mapping, resolved against base_dir; cull_back_faces;
// the render keys (read_robot_render_keys). Unknown keys are an Error (finish()).
template <typename Config>
void read_robot_section(ConfigReader robot, const std::string& base_dir, Config* config) {
  config->robot_model =
      resolve_config_path(base_dir, robot.get<std::string>("model", config->robot_model));
  for (const std::string& p : robot.get<std::vector<std::string>>("package_paths", {}))
    config->package_paths.push_back(resolve_config_path(base_dir, p));
  config->mapping_path = resolve_config_path(base_dir, robot.require<std::string>("mapping"));
  config->robot_cull_back_faces =
      robot.get<bool>("cull_back_faces", config->robot_cull_back_faces);
  read_robot_render_keys(robot, &config->robot_render);
  robot.finish();
}

// What every shard records after its config text: one comment line per input file the config
// names whose content shapes the pairs (the hand mapping; the robot's URDF when the model is a
// file, not builtin:; the human mesh when one is set), with its name, size and CRC-32, e.g.
//   # input: mapping shadow_e_right.yaml, 2301 bytes, crc32 0x1c2d3e4f
// so that a rerun after one of them changed does not take the old shards for its own
// (shard_runner.h refuses to mix them) and a shard says what it was made from. Error naming the
// file when one cannot be read.
std::string input_files_record(const std::string& mapping_path, const std::string& robot_model,
                               const std::string& human_mesh_path);
// The shard ranges for num_shards shards: fractions give round(f_train n) train shards, then
// round(f_val n) val shards, the rest test, in shard order; ranges must end at num_shards.
void resolve_split(const SplitSpec& spec, int64_t num_shards, ShardRange ranges[3]);

// Reads and checks a config file. Throws Error naming the file (and line) for YAML errors,
// unknown keys (with the closest valid one), bad values (non-positive counts, fractions that do
// not sum to 1, ranges that do not partition the shards, a deflate level outside 0..9), and
// everything the nested readers reject.
DatasetConfig load_dataset_config(const std::string& path);
// The same from text; relative paths start at base_dir.
DatasetConfig parse_dataset_config(const std::string& yaml_text, const std::string& origin,
                                   const std::string& base_dir);

}  // namespace transteleop
