#include "dataset/dataset_config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "render/error.h"

namespace transteleop {

namespace fs = std::filesystem;

const char* DatasetConfig::split_of(int64_t shard) const {
  for (int s = 0; s < 3; ++s)
    if (shard >= split_ranges[s].begin && shard < split_ranges[s].end) return kSplitNames[s];
  TT_CHECK(false, "shard ", shard, " is outside [0, ", num_shards, ")");
}

namespace {

std::string resolve(const std::string& base_dir, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute() || path.rfind("builtin:", 0) == 0) return path;
  return (fs::path(base_dir) / path).lexically_normal().string();
}

void read_split(ConfigReader split, DatasetConfig* config) {
  const bool has_fractions = split.has("fractions"), has_ranges = split.has("ranges");
  if (has_fractions == has_ranges)
    throw Error(str(split.where(), ": give exactly one of 'fractions' (e.g. {train: 0.8, val: "
                    "0.1, test: 0.1}) or 'ranges' (e.g. {train: [0, 8], val: [8, 9], test: [9, "
                    "10]})"));
  const int64_t n = config->num_shards;
  if (has_fractions) {
    ConfigReader fractions = split.section("fractions");
    double f[3], sum = 0;
    for (int s = 0; s < 3; ++s) {
      f[s] = fractions.get<double>(kSplitNames[s], 0.0);
      if (!(f[s] >= 0.0 && f[s] <= 1.0))
        throw Error(str(fractions.where(), ": '", kSplitNames[s], "' = ", f[s],
                        " is not a fraction in [0, 1]"));
      sum += f[s];
    }
    fractions.finish();
    if (std::abs(sum - 1.0) > 1e-6)
      throw Error(str(fractions.where(), ": the fractions sum to ", sum, ", expected 1"));
    // Shard counts: train and val rounded, test gets the rest; contiguous in that order.
    const int64_t train = std::llround(f[0] * double(n));
    const int64_t val = std::min<int64_t>(n - train, std::llround(f[1] * double(n)));
    config->split_ranges[0] = {0, train};
    config->split_ranges[1] = {train, train + val};
    config->split_ranges[2] = {train + val, n};
  } else {
    ConfigReader ranges = split.section("ranges");
    int64_t expected_begin = 0;
    for (int s = 0; s < 3; ++s) {
      const auto range = ranges.get<std::vector<int64_t>>(kSplitNames[s], {expected_begin, expected_begin});
      if (range.size() != 2 || range[0] > range[1])
        throw Error(str(ranges.where(), ": '", kSplitNames[s],
                        "' expects [begin, end) shard indices with begin <= end"));
      if (range[0] != expected_begin)
        throw Error(str(ranges.where(), ": '", kSplitNames[s], "' starts at shard ", range[0],
                        ", expected ", expected_begin, " (train, val, test must follow each other "
                        "and cover [0, num_shards) = [0, ", n, "))"));
      config->split_ranges[s] = {range[0], range[1]};
      expected_begin = range[1];
    }
    ranges.finish();
    if (expected_begin != n)
      throw Error(str(ranges.where(), ": the ranges end at shard ", expected_begin,
                      ", expected num_shards = ", n, " (every shard needs a split)"));
  }
  split.finish();
}

}  // namespace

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
  read_split(root.section("split"), &config);
  config.max_attempts = root.get<int>("max_attempts", config.max_attempts);
  if (config.max_attempts < 1)
    throw Error(str(root.where(), ": max_attempts = ", config.max_attempts, ", expected >= 1"));
  config.deflate_level = root.get<int>("deflate_level", config.deflate_level);
  if (config.deflate_level < 0 || config.deflate_level > 9)
    throw Error(str(root.where(), ": deflate_level = ", config.deflate_level, ", expected 0..9"));

  ConfigReader robot = root.section("robot");
  config.robot_model = resolve(base_dir, robot.get<std::string>("model", config.robot_model));
  for (const std::string& p : robot.get<std::vector<std::string>>("package_paths", {}))
    config.package_paths.push_back(resolve(base_dir, p));
  config.mapping_path = resolve(base_dir, robot.require<std::string>("mapping"));
  robot.finish();

  ConfigReader human = root.section("human");
  config.human_mesh_path = resolve(base_dir, human.get<std::string>("mesh", ""));
  human.finish();

  config.pose_sampler = read_pose_sampler_config(root.section("pose_sampler"));
  config.retarget = read_retarget_options(root.section("retarget"));
  root.finish();
  return config;
}

DatasetConfig load_dataset_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(str("config '", path, "': cannot open the file (does it exist?)"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string base = fs::path(path).parent_path().string();
  return parse_dataset_config(text, path, base.empty() ? "." : base);
}

}  // namespace transteleop
