// Every shipped dataset config (configs/dataset/*.yaml) and robot hand mapping
// (configs/robots/*.yaml) is read by the project's own readers, and the demo datasets hold what
// their comments and the docs say.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/config_reader.h"
#include "core/error.h"
#include "dataset/dataset_config.h"
#include "dataset/hand_mapping.h"
#include "render/robot_loader.h"
#include "tests/core/shipped_configs.h"

namespace transteleop {
namespace {

using testing::config_name;
using testing::shipped_configs;

std::string dataset_config(const std::string& name) {
  return (testing::shipped_configs_dir() / "dataset" / name).string();
}

TEST(ShippedDatasetConfigs, EveryOneLoads) {
  for (const std::string& path : shipped_configs("dataset")) {
    SCOPED_TRACE(path);
    try {
      const DatasetConfig c = load_dataset_config(path);
      EXPECT_GT(c.total_samples(), 0);
      // The splits partition the shards, in the order train, val, test; the shifted_* configs
      // are test sets only (the ablation's generalisation sets, docs/evaluation.md).
      EXPECT_EQ(c.split_ranges[0].begin, 0);
      if (config_name(path).rfind("shifted_", 0) == 0) {
        EXPECT_EQ(c.split_ranges[1].end, 0);
        EXPECT_GT(c.num_shards, 0);
      } else {
        EXPECT_GT(c.split_ranges[0].end, 0);
      }
      EXPECT_EQ(c.split_ranges[1].begin, c.split_ranges[0].end);
      EXPECT_EQ(c.split_ranges[2].begin, c.split_ranges[1].end);
      EXPECT_EQ(c.split_ranges[2].end, c.num_shards);
      EXPECT_TRUE(std::filesystem::is_regular_file(c.mapping_path)) << c.mapping_path;
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

// docs/results/compact_20k.md's dataset: the demo config at 20,000 pairs in 80 shards, seed 7.
TEST(ShippedDatasetConfigs, Demo20kIsTheDemoAtTwentyThousandPairs) {
  const DatasetConfig demo = load_dataset_config(dataset_config("demo.yaml"));
  const DatasetConfig big = load_dataset_config(dataset_config("demo_20k.yaml"));
  EXPECT_EQ(demo.total_samples(), 2000);
  EXPECT_EQ(demo.num_shards, 8);
  EXPECT_EQ(big.seed, 7u);
  EXPECT_EQ(big.num_shards, 80);
  EXPECT_EQ(big.total_samples(), 20000);
  EXPECT_EQ(big.split_ranges[0].end, 60);  // 60 train, 10 val, 10 test shards
  EXPECT_EQ(big.split_ranges[1].end, 70);
  EXPECT_NE(big.seed, demo.seed);
  EXPECT_EQ(big.samples_per_shard, demo.samples_per_shard);
  EXPECT_EQ(big.max_attempts, demo.max_attempts);
  EXPECT_EQ(big.deflate_level, demo.deflate_level);
  EXPECT_EQ(big.robot_model, demo.robot_model);
  EXPECT_EQ(big.mapping_path, demo.mapping_path);
  EXPECT_EQ(big.robot_render.primitive_segments, 8);
  EXPECT_EQ(big.robot_render.primitive_segments, demo.robot_render.primitive_segments);
  EXPECT_TRUE(big.robot_render.at_crop_resolution);
  EXPECT_TRUE(demo.robot_render.at_crop_resolution);
  EXPECT_EQ(big.human_cull_back_faces, demo.human_cull_back_faces);
  EXPECT_EQ(big.sensor_noise_enabled, demo.sensor_noise_enabled);
}

// A mapping names the robot it was written for; it is checked against that robot's model.
TEST(ShippedRobotMappings, EveryOneLoadsAgainstItsRobot) {
  for (const std::string& path : shipped_configs("robots")) {
    SCOPED_TRACE(path);
    try {
      ConfigReader root = ConfigReader::load(path);
      const std::string robot = root.require<std::string>("robot");
      RobotLoadOptions options;
      options.load_meshes = false;
      const RobotModel model = load_robot_model(robot, options);
      const HandMapping m = load_hand_mapping(path, model);
      EXPECT_EQ(m.robot, robot);
      EXPECT_FALSE(m.fingers.empty());
      EXPECT_FALSE(m.output_joint_names.empty());
      EXPECT_EQ(m.output_dofs.size(), m.output_joint_names.size());
      if (config_name(path) == "shadow_e_right.yaml") {
        // The release's 22 joints, in its order (docs/paper_facts.md section 3).
        EXPECT_EQ(m.fingers.size(), 5u);
        ASSERT_EQ(m.output_joint_names.size(), 22u);
        EXPECT_EQ(m.output_joint_names.front(), "rh_FFJ4");
        EXPECT_EQ(m.output_joint_names.back(), "rh_THJ1");
        EXPECT_EQ(m.human_side, HandSide::kRight);
      }
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
  }
}

}  // namespace
}  // namespace transteleop
