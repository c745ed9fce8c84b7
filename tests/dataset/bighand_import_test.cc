#include "dataset/bighand_import.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "dataset/retarget_seeds.h"
#include "dataset/shard_reader.h"
#include "render/hand_crop.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"
#include "tests/core/error_text.h"
#include "tests/dataset/bighand_layout.h"
#include "tests/dataset/quiet_run.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

using testing::error_of;
using testing::quiet;

TEST(BigHandImport, LabelsRoundTripAndBadLinesNameFileAndLine) {
  const std::string dir = testing::fresh_test_dir("bighand_labels");
  std::vector<BigHandFrame> frames(2);
  frames[0].name = "image_D00000001.png";
  frames[1].name = "image_D00000002.png";
  for (int k = 0; k < 21; ++k) {
    frames[0].keypoints_mm[k] = {k * 1.5, -k * 2.25, 300.0 + k};
    frames[1].keypoints_mm[k] = {-k * 0.125, k * 3.0, 310.0 - k};
  }
  write_bighand_labels(dir + "/labels.txt", frames);
  const auto back = read_bighand_labels(dir + "/labels.txt");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].name, "image_D00000002.png");
  for (int k = 0; k < 21; ++k) EXPECT_EQ(back[0].keypoints_mm[k], frames[0].keypoints_mm[k]);

  std::ofstream(dir + "/short.txt") << "# comment\n\nimage_D1.png 1 2 3\n";
  std::string msg = error_of([&] { read_bighand_labels(dir + "/short.txt"); });
  EXPECT_NE(msg.find("short.txt', line 3: 4 fields, expected 64"), std::string::npos) << msg;
  std::string line = "image_D1.png";
  for (int i = 0; i < 63; ++i) line += i == 40 ? " 1.5x" : " 1";
  std::ofstream(dir + "/bad.txt") << line << "\n";
  msg = error_of([&] { read_bighand_labels(dir + "/bad.txt"); });
  EXPECT_NE(msg.find("line 1: keypoint"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'1.5x'"), std::string::npos) << msg;
}

TEST(BigHandImport, ImportsRenderedFramesWithTheSameCropAndRetargeting) {
  const std::string dir = testing::fresh_test_dir("bighand_import");
  const testing::BigHandLayout layout = testing::make_bighand_layout(dir, 4);  // + empty + degenerate
  const BigHandImportConfig config = parse_bighand_import_config(
      testing::bighand_import_config_text(3, "{ranges: {train: [0, 1], val: [1, 2], test: [2, 2]}}"),
      "import.yaml", dir);
  const std::string out = dir + "/out";
  const RunReport report = import_bighand(config, layout.labels, layout.depth_dir, out, quiet({0, 2}, 2));
  EXPECT_EQ(report.shards_written, 2);  // 6 frames, 3 per shard
  EXPECT_EQ(report.pairs_written, 4);
  EXPECT_EQ(report.rejected.human_crop, 1);  // the empty frame
  EXPECT_EQ(report.rejected.retarget, 1);    // the degenerate labels

  // What the import must have computed, recomputed here with the same library functions.
  const RobotModel robot = load_robot_model(kShadowBuiltinSpec);
  const HandMapping mapping = load_hand_mapping(config.mapping_path, robot);
  Retargeter retargeter(robot, mapping, config.retarget);
  const HumanHandModel human = HumanHandModel::load(default_human_hand_path(HandSide::kRight), HandSide::kRight);
  retargeter.set_seeds(prototype_seed_configurations(&retargeter, human));

  ShardReader train(shard_file_path(out, "train", 0)), val(shard_file_path(out, "val", 1));
  EXPECT_EQ(train.size(), 3);
  EXPECT_EQ(val.size(), 1);  // frames 3 (hand), 4 (empty), 5 (degenerate)
  EXPECT_EQ(val.info().rejected.human_crop, 1);
  EXPECT_EQ(val.info().rejected.retarget, 1);
  EXPECT_EQ(train.info().origin, "recording");
  EXPECT_NE(train.info().generator_config.find("Training_Annotation.txt, 6 frames, crc32 0x"), std::string::npos);
  for (int f = 0; f < 4; ++f) {
    SCOPED_TRACE(f);
    const Pair pair = f < 3 ? train.read(f) : val.read(0);
    const BigHandFrame& frame = layout.frames[size_t(f)];
    EXPECT_EQ(pair.frame_name, frame.name);
    EXPECT_EQ(pair.seed, uint64_t(f));
    EXPECT_EQ(pair.origin, PairOrigin::kRecording);
    EXPECT_TRUE(std::isnan(pair.hand_scale));
    EXPECT_TRUE(std::isnan(pair.hand_angles_rad[3]));
    std::array<Eigen::Vector3d, kNumBigHandKeypoints> keypoints_m;
    for (int k = 0; k < 21; ++k) {
      keypoints_m[k] = 1e-3 * frame.keypoints_mm[k];
      EXPECT_EQ(pair.human_keypoints_camera_m[k], keypoints_m[k].cast<float>());
    }
    // The crop is render/'s crop_hand of the 16-bit PNG, bit for bit.
    const CropResult crop = crop_hand(read_depth_png_mm(layout.depth_dir + "/" + frame.name), config.human_crop);
    ASSERT_TRUE(crop.found);
    EXPECT_EQ(cv::countNonZero(crop.image != pair.human_crop), 0);
    // The joints are the retargeting of the labels.
    const RetargetResult result = retargeter.retarget(keypoints_m);
    for (int j = 0; j < kPairNumJoints; ++j) EXPECT_EQ(pair.joints_rad[j], float(result.joints_rad[j])) << j;
    EXPECT_GT(cv::countNonZero(pair.robot_crop < 1.0f), 300);
  }
}

TEST(BigHandImport, RobotRenderKeysAreReadCheckedAndUsed) {
  const std::string mapping = std::string(TT_SOURCE_DIR) + "/configs/robots/shadow_e_right.yaml";
  auto text = [&](const std::string& robot_keys) {
    return "frames_per_shard: 10\nsplit: {fractions: {train: 1}}\nrobot: {mapping: " + mapping + robot_keys + "}\n";
  };
  const BigHandImportConfig defaults = parse_bighand_import_config(text(""), "import.yaml", ".");
  EXPECT_EQ(defaults.robot_render.primitive_segments, 8);  // the dataset config's defaults
  EXPECT_TRUE(defaults.robot_render.at_crop_resolution);
  const BigHandImportConfig set = parse_bighand_import_config(
      text(", primitive_segments: 3, render_at_crop_resolution: false"), "import.yaml", ".");
  EXPECT_EQ(set.robot_render.primitive_segments, 3);
  EXPECT_FALSE(set.robot_render.at_crop_resolution);
  const std::string msg =
      error_of([&] { parse_bighand_import_config(text(", primitive_segments: 2"), "import.yaml", "."); });
  EXPECT_NE(msg.find("import.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("primitive_segments = 2"), std::string::npos) << msg;

  // The keys reach the renderer: triangular fingers give another robot image than octagonal ones.
  const std::string dir = testing::fresh_test_dir("bighand_render_keys");
  const testing::BigHandLayout layout = testing::make_bighand_layout(dir, 1);
  auto first_pair = [&](const BigHandImportConfig& config, const std::string& out) {
    import_bighand(config, layout.labels, layout.depth_dir, out, quiet({0, 1}, 1));
    return ShardReader(shard_file_path(out, "train", 0)).read(0);
  };
  const Pair a = first_pair(defaults, dir + "/out_default"), b = first_pair(set, dir + "/out_set");
  EXPECT_EQ(cv::countNonZero(a.human_crop != b.human_crop), 0);
  EXPECT_GT(cv::countNonZero(a.robot_crop != b.robot_crop), 20);
}

TEST(BigHandImport, MissingDepthImageIsAnErrorNamingIt) {
  const std::string dir = testing::fresh_test_dir("bighand_missing");
  const testing::BigHandLayout layout = testing::make_bighand_layout(dir, 1);
  std::filesystem::remove(layout.depth_dir + "/" + layout.frames[0].name);
  const BigHandImportConfig config = parse_bighand_import_config(
      testing::bighand_import_config_text(10, "{fractions: {train: 1}}"), "import.yaml", dir);
  const std::string msg = error_of(
      [&] { import_bighand(config, layout.labels, layout.depth_dir, dir + "/out", quiet({0, 1}, 1)); });
  EXPECT_NE(msg.find(layout.frames[0].name), std::string::npos) << msg;
  EXPECT_FALSE(std::filesystem::exists(shard_file_path(dir + "/out", "train", 0)));
}

}  // namespace
}  // namespace transteleop
