#include "dataset/dataset_config.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "core/error.h"
#include "dataset/shard_format.h"
#include "render/render_config.h"

namespace transteleop {

namespace fs = std::filesystem;

const char* DatasetConfig::split_of(int64_t shard) const {
  for (int s = 0; s < 3; ++s)
    if (shard >= split_ranges[s].begin && shard < split_ranges[s].end) return kSplitNames[s];
  TT_CHECK(false, "shard ", shard, " is outside [0, ", num_shards, ")");
}

std::string resolve_config_path(const std::string& base_dir, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute() || path.rfind("builtin:", 0) == 0) return path;
  return (fs::path(base_dir) / path).lexically_normal().string();
}

std::string input_files_record(const std::string& mapping_path, const std::string& robot_model,
                               const std::string& human_mesh_path) {
  std::string record;
  auto add = [&record](const char* what, const std::string& path) {
    const std::string bytes = read_text_file(path, what);
    const uint32_t crc = crc32_update(0, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
    char crc_text[16];
    std::snprintf(crc_text, sizeof crc_text, "0x%08x", crc);
    record += str("\n# input: ", what, " ", fs::path(path).filename().string(), ", ", bytes.size(), " bytes, crc32 ",
                  crc_text);
  };
  add("mapping", mapping_path);
  if (robot_model.rfind("builtin:", 0) != 0) add("robot", robot_model);
  if (!human_mesh_path.empty()) add("human mesh", human_mesh_path);
  return record + "\n";
}

void read_robot_render_keys(ConfigReader& robot, RobotRenderOptions* render) {
  render->primitive_segments = robot.get<int>("primitive_segments", render->primitive_segments);
  if (render->primitive_segments < 3)
    throw Error(str(robot.where(), ": primitive_segments = ", render->primitive_segments,
                    ", expected >= 3 (segments around a cylinder or sphere)"));
  render->at_crop_resolution = robot.get<bool>("render_at_crop_resolution", render->at_crop_resolution);
}

SplitSpec read_split_spec(ConfigReader split) {
  SplitSpec spec;
  spec.where = split.where();
  const bool has_fractions = split.has("fractions"), has_ranges = split.has("ranges");
  if (has_fractions == has_ranges)
    throw Error(str(split.where(), ": give exactly one of 'fractions' (e.g. {train: 0.8, val: "
                    "0.1, test: 0.1}) or 'ranges' (e.g. {train: [0, 8], val: [8, 9], test: [9, "
                    "10]})"));
  spec.by_fractions = has_fractions;
  if (has_fractions) {
    ConfigReader fractions = split.section("fractions");
    spec.where = fractions.where();
    double sum = 0;
    for (int s = 0; s < 3; ++s) {
      const double f = fractions.get<double>(kSplitNames[s], 0.0);
      if (!(f >= 0.0 && f <= 1.0))
        throw Error(str(fractions.where(), ": '", kSplitNames[s], "' = ", f,
                        " is not a fraction in [0, 1]"));
      spec.fractions[s] = f;
      sum += f;
    }
    fractions.finish();
    if (std::abs(sum - 1.0) > 1e-6)
      throw Error(str(fractions.where(), ": the fractions sum to ", sum, ", expected 1"));
  } else {
    ConfigReader ranges = split.section("ranges");
    spec.where = ranges.where();
    int64_t expected_begin = 0;
    for (int s = 0; s < 3; ++s) {
      const auto range =
          ranges.get<std::vector<int64_t>>(kSplitNames[s], {expected_begin, expected_begin});
      if (range.size() != 2 || range[0] > range[1])
        throw Error(str(ranges.where(), ": '", kSplitNames[s],
                        "' expects [begin, end) shard indices with begin <= end"));
      if (range[0] != expected_begin)
        throw Error(str(ranges.where(), ": '", kSplitNames[s], "' starts at shard ", range[0],
                        ", expected ", expected_begin,
                        " (train, val, test must follow each other from shard 0)"));
      spec.ranges[s] = {range[0], range[1]};
      expected_begin = range[1];
    }
    ranges.finish();
  }
  split.finish();
  return spec;
}

void resolve_split(const SplitSpec& spec, int64_t num_shards, ShardRange ranges[3]) {
  const int64_t n = num_shards;
  if (spec.by_fractions) {
    // Shard counts: train and val rounded, test gets the rest; contiguous in that order.
    const int64_t train = std::min<int64_t>(n, std::llround(spec.fractions[0] * double(n)));
    const int64_t val = std::min<int64_t>(n - train, std::llround(spec.fractions[1] * double(n)));
    ranges[0] = {0, train};
    ranges[1] = {train, train + val};
    ranges[2] = {train + val, n};
    return;
  }
  if (spec.ranges[2].end != n)
    throw Error(str(spec.where, ": the ranges end at shard ", spec.ranges[2].end,
                    ", expected num_shards = ", n, " (every shard needs a split)"));
  for (int s = 0; s < 3; ++s) ranges[s] = spec.ranges[s];
}

DatasetConfig parse_dataset_config(const std::string& yaml_text, const std::string& origin,
                                   const std::string& base_dir) {
  DatasetConfig config;
  config.yaml_text = yaml_text;
  config.origin = origin;
  config.base_dir = base_dir;
  ConfigReader root = ConfigReader::parse(yaml_text, origin);

  config.seed = root.get<uint64_t>("seed", config.seed);
  config.num_shards = root.require<int64_t>("num_shards");
  config.samples_per_shard = root.require<int64_t>("samples_per_shard");
  if (config.num_shards < 1)
    throw Error(str(root.where(), ": num_shards = ", config.num_shards, ", expected >= 1"));
  if (config.samples_per_shard < 1)
    throw Error(str(root.where(), ": samples_per_shard = ", config.samples_per_shard,
                    ", expected >= 1"));
  resolve_split(read_split_spec(root.section("split")), config.num_shards, config.split_ranges);
  config.max_attempts = root.get_at_least<int>("max_attempts", config.max_attempts, 1);
  config.deflate_level = root.get_in_range<int>("deflate_level", config.deflate_level, 0, 9);

  read_robot_section(root.section("robot"), base_dir, &config);

  ConfigReader human = root.section("human");
  config.human_mesh_path = resolve_config_path(base_dir, human.get<std::string>("mesh", ""));
  config.human_cull_back_faces = human.get<bool>("cull_back_faces", config.human_cull_back_faces);
  if (human.has("forearm")) {
    ConfigReader forearm = human.section("forearm");
    ForearmShape& shape = config.forearm;
    config.human_forearm = forearm.get<bool>("enabled", config.human_forearm);
    shape.length_m = forearm.get<double>("length_m", shape.length_m);
    shape.wrist_width_m = forearm.get<double>("wrist_width_m", shape.wrist_width_m);
    shape.wrist_thickness_m = forearm.get<double>("wrist_thickness_m", shape.wrist_thickness_m);
    shape.elbow_width_m = forearm.get<double>("elbow_width_m", shape.elbow_width_m);
    shape.elbow_thickness_m = forearm.get<double>("elbow_thickness_m", shape.elbow_thickness_m);
    shape.dome_m = forearm.get<double>("dome_m", shape.dome_m);
    validate_forearm_shape(shape, forearm.where());
    forearm.finish();
  }
  human.finish();

  config.pose_sampler = read_pose_sampler_config(root.section("pose_sampler"));
  config.retarget = read_retarget_options(root.section("retarget"));
  config.sensor_noise =
      read_sensor_noise_options(root.section("sensor_noise"), &config.sensor_noise_enabled);
  config.human_crop = read_hand_crop_options(root.section("human_crop"));
  config.robot_crop = read_keypoint_crop_options(root.section("robot_crop"));
  if (config.human_crop.output_size_px != kPairCropSizePx ||
      config.robot_crop.output_size_px != kPairCropSizePx)
    throw Error(str(root.where(), ": human_crop and robot_crop output_size_px must be ",
                    kPairCropSizePx, " (the shard format's crop size), found ",
                    config.human_crop.output_size_px, " and ", config.robot_crop.output_size_px));
  root.finish();
  return config;
}

DatasetConfig load_dataset_config(const std::string& path) {
  const std::string text = read_text_file(path, "config");
  const std::string base = fs::path(path).parent_path().string();
  return parse_dataset_config(text, path, base.empty() ? "." : base);
}

}  // namespace transteleop
