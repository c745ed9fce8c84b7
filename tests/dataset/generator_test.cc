// The sharded run (dataset/shard_runner.h) with makers built here, and the synthetic pipeline
// (dataset/generator.h) end to end on a tiny config.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/error.h"
#include "dataset/shard_reader.h"
#include "dataset/shard_runner.h"
#include "tests/dataset/quiet_run.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;
using testing::quiet;

// Slot (k, i) -> test_pair(seed(k, i)); every 7th slot is dropped (a rejected recording frame),
// every 5th accepted one counts 2 rejected candidates before it. Sleeps a slot-dependent time so
// that the threads finish out of order.
class TestMaker : public PairMaker {
 public:
  explicit TestMaker(std::atomic<int>* calls, int64_t throw_at = -1) : calls_(calls), throw_at_(throw_at) {}
  SlotOutcome make(int64_t shard, int64_t index, Pair* pair) override {
    ++*calls_;
    const uint64_t seed = uint64_t(shard) * 1000 + uint64_t(index);
    if (int64_t(seed) == throw_at_) throw Error("test maker: bad input at slot 1003");
    std::this_thread::sleep_for(std::chrono::microseconds(testing::test_mix(seed) % 300));
    SlotOutcome out;
    if (seed % 7 == 3) {
      out.rejected.retarget = 1;
      return out;
    }
    *pair = testing::test_pair(seed);
    out.accepted = true;
    if (seed % 5 == 0) out.rejected.human_crop = 2;
    times_.add("make", 0.001);
    return out;
  }
  StageTimes stage_times() const override { return times_; }

 private:
  std::atomic<int>* calls_;
  int64_t throw_at_;
  StageTimes times_;
};

ShardPlan test_plan(const std::string& config = "seed: 1\n") {
  ShardPlan plan;
  plan.num_shards = 5;
  plan.split = [](int64_t k) { return std::string(k < 3 ? "train" : k == 3 ? "val" : "test"); };
  plan.capacity = [](int64_t k) { return k == 2 ? int64_t(0) : int64_t(70 + 10 * k); };
  plan.origin = "recording";
  plan.generator_config = config;
  plan.source_revision = "test";
  return plan;
}

TEST(ShardRunner, ShardsHoldTheSlotsInOrderWithTheirRejects) {
  const std::string dir = testing::fresh_test_dir("runner_order");
  std::atomic<int> calls{0};
  const RunReport report = run_shards(
      test_plan(), [&] { return std::make_unique<TestMaker>(&calls); }, dir, quiet({0, 5}, 3));
  EXPECT_EQ(report.shards_written, 5);
  EXPECT_EQ(report.shards_skipped, 0);
  int64_t pairs = 0, rejected = 0;
  for (int64_t k = 0; k < 5; ++k) {
    SCOPED_TRACE(k);
    const std::string path = shard_file_path(dir, test_plan().split(k), k);
    ShardReader reader(path);
    EXPECT_EQ(reader.info().shard_index, k);
    EXPECT_EQ(reader.info().split, test_plan().split(k));
    EXPECT_EQ(reader.info().capacity, test_plan().capacity(k));
    // Walk the slots as the maker defines them: the accepted ones are the shard's samples, in order.
    int64_t row = 0, shard_rejected_retarget = 0, shard_rejected_crop = 0;
    for (int64_t i = 0; i < test_plan().capacity(k); ++i) {
      const uint64_t seed = uint64_t(k) * 1000 + uint64_t(i);
      if (seed % 7 == 3) {
        ++shard_rejected_retarget;
        continue;
      }
      if (seed % 5 == 0) shard_rejected_crop += 2;
      ASSERT_LT(row, reader.size());
      EXPECT_EQ(reader.read(row).seed, testing::test_pair(seed).seed) << "row " << row;
      ++row;
    }
    EXPECT_EQ(reader.size(), row);
    EXPECT_EQ(reader.info().rejected.retarget, shard_rejected_retarget);
    EXPECT_EQ(reader.info().rejected.human_crop, shard_rejected_crop);
    pairs += row;
    rejected += shard_rejected_retarget + shard_rejected_crop;
  }
  EXPECT_EQ(report.pairs_written, pairs);
  EXPECT_EQ(report.rejected.total(), rejected);
  EXPECT_EQ(calls.load(), 70 + 80 + 0 + 100 + 110);
  ASSERT_EQ(report.stages.seconds.size(), 1u);
  EXPECT_NEAR(report.stages.seconds[0].second, 0.001 * double(pairs), 1e-9);
}

TEST(ShardRunner, BytesDoNotDependOnTheThreadCount) {
  std::atomic<int> calls{0};
  auto factory = [&] { return std::make_unique<TestMaker>(&calls); };
  const std::string one = testing::fresh_test_dir("runner_threads1");
  const std::string three = testing::fresh_test_dir("runner_threads3");
  run_shards(test_plan(), factory, one, quiet({0, 2}, 1));
  run_shards(test_plan(), factory, three, quiet({0, 2}, 3));
  for (int64_t k = 0; k < 2; ++k) {
    const std::string a = testing::read_bytes(shard_file_path(one, "train", k));
    const std::string b = testing::read_bytes(shard_file_path(three, "train", k));
    ASSERT_GT(a.size(), 1000u);
    EXPECT_TRUE(a == b) << "shard " << k;
  }
}

TEST(ShardRunner, RerunSkipsCompleteShardsAndRedoesTheRest) {
  const std::string dir = testing::fresh_test_dir("runner_resume");
  std::atomic<int> calls{0};
  auto factory = [&] { return std::make_unique<TestMaker>(&calls); };
  run_shards(test_plan(), factory, dir, quiet({0, 2}, 2));  // a node that did shards 0 and 1
  const std::string shard0 = shard_file_path(dir, "train", 0);
  const std::string shard1 = shard_file_path(dir, "train", 1);
  const std::string shard3 = shard_file_path(dir, "val", 3);
  const std::string shard0_bytes = testing::read_bytes(shard0);
  // A killed run: shard 1 damaged at its final name (e.g. copied half-way), a partial shard 3.
  fs::resize_file(shard1, fs::file_size(shard1) / 3);
  fs::create_directories(fs::path(shard3).parent_path());
  fs::copy_file(shard0, partial_shard_path(shard3));

  calls = 0;
  const RunReport report = run_shards(test_plan(), factory, dir, quiet({0, 5}, 2));
  EXPECT_EQ(report.shards_skipped, 1);  // shard 0
  EXPECT_EQ(report.shards_written, 4);  // 1 (damaged), 2 (empty), 3, 4
  EXPECT_EQ(calls.load(), 80 + 100 + 110);
  EXPECT_TRUE(testing::read_bytes(shard0) == shard0_bytes);
  EXPECT_FALSE(fs::exists(partial_shard_path(shard3)));
  EXPECT_EQ(ShardReader(shard1).size(), ShardReader(shard1).info().count);
  EXPECT_TRUE(ShardReader(shard3).info().complete);

  calls = 0;
  const RunReport again = run_shards(test_plan(), factory, dir, quiet({0, 5}, 2));
  EXPECT_EQ(again.shards_skipped, 5);
  EXPECT_EQ(calls.load(), 0);
}

TEST(ShardRunner, ShardsOfAnotherConfigAreNotOverwritten) {
  const std::string dir = testing::fresh_test_dir("runner_other_config");
  std::atomic<int> calls{0};
  auto factory = [&] { return std::make_unique<TestMaker>(&calls); };
  run_shards(test_plan("seed: 1\n"), factory, dir, quiet({0, 1}, 1));
  try {
    run_shards(test_plan("seed: 2\n"), factory, dir, quiet({0, 1}, 1));
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another generator config"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("shard-00000.h5"), std::string::npos) << e.what();
  }
}

// Output written before the config text recorded the input files (the legacy form) is still
// this config's: its complete shards are kept and the rest are written in the same form, so the
// directory stays of one config; a directory holding both forms is an error.
TEST(ShardRunner, ShardsOfTheLegacyConfigFormAreKeptAndMatched) {
  const std::string dir = testing::fresh_test_dir("runner_legacy_config");
  std::atomic<int> calls{0};
  auto factory = [&] { return std::make_unique<TestMaker>(&calls); };
  run_shards(test_plan("seed: 1\n"), factory, dir, quiet({0, 1}, 1));  // written by an older build
  ShardPlan now = test_plan("seed: 1\n# input: mapping m.yaml, 9 bytes, crc32 0x00000001\n");
  now.legacy_generator_config = "seed: 1\n";
  const RunReport report = run_shards(now, factory, dir, quiet({0, 2}, 1));
  EXPECT_EQ(report.shards_skipped, 1);
  EXPECT_EQ(report.shards_written, 1);
  EXPECT_EQ(ShardReader(shard_file_path(dir, "train", 1)).info().generator_config, "seed: 1\n");

  const std::string mixed = testing::fresh_test_dir("runner_mixed_config");
  run_shards(test_plan("seed: 1\n"), factory, mixed, quiet({0, 1}, 1));
  run_shards(test_plan(now.generator_config), factory, mixed, quiet({1, 2}, 1));
  try {
    run_shards(now, factory, mixed, quiet({0, 3}, 1));
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("both before and after"), std::string::npos) << e.what();
  }
}

TEST(ShardRunner, MakerErrorStopsTheRunAndLeavesNoShardAtAFinalName) {
  const std::string dir = testing::fresh_test_dir("runner_error");
  std::atomic<int> calls{0};
  try {
    run_shards(test_plan(), [&] { return std::make_unique<TestMaker>(&calls, 1003); }, dir,
               quiet({0, 2}, 2));
    FAIL() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("slot 1003"), std::string::npos) << e.what();
  }
  // Shard 0 may have been completed before the failure; shard 1 must not look complete.
  EXPECT_FALSE(fs::exists(shard_file_path(dir, "train", 1)));
  EXPECT_FALSE(fs::exists(partial_shard_path(shard_file_path(dir, "train", 1))));
}

TEST(ShardRunner, ParsesShardRanges) {
  EXPECT_EQ(parse_shard_range("100:200", 400).begin, 100);
  EXPECT_EQ(parse_shard_range("100:200", 400).end, 200);
  EXPECT_EQ(parse_shard_range(":5", 400).begin, 0);
  EXPECT_EQ(parse_shard_range("390:", 400).end, 400);
  EXPECT_EQ(parse_shard_range("7", 400).end, 8);
  EXPECT_THROW(parse_shard_range("3:2", 400), Error);
  EXPECT_THROW(parse_shard_range("0:401", 400), Error);
  EXPECT_THROW(parse_shard_range("a:b", 400), Error);
  EXPECT_THROW(parse_shard_range("-1:3", 400), Error);
  EXPECT_EQ(shard_file_path("out", "val", 42), "out/val/shard-00042.h5");
}

}  // namespace
}  // namespace transteleop

// ---------------------------------------------------------------------------------------------
// The synthetic pipeline end to end (needs the fetched WebXR hand mesh, as every human-hand test).

#include "dataset/generator.h"
#include "dataset/pose_sampler.h"
#include "render/sensor_noise.h"
#include "render/shadow_builtin.h"

namespace transteleop {
namespace {

DatasetConfig tiny_config(int64_t shards = 2, int64_t samples = 6) {
  const std::string text = str("seed: 5\nnum_shards: ", shards, "\nsamples_per_shard: ", samples,
                               "\nsplit: {fractions: {train: 0.5, val: 0.5, test: 0}}\n"
                               "robot: {mapping: ../robots/shadow_e_right.yaml}\n");
  return parse_dataset_config(text, "tiny.yaml", std::string(TT_SOURCE_DIR) + "/configs/dataset");
}

std::shared_ptr<const GeneratorModels> tiny_models() {
  static const std::shared_ptr<const GeneratorModels> models = load_generator_models(tiny_config());
  return models;
}

TEST(Generator, ShardBytesAreTheSameForOneAndTwoThreads) {
  const DatasetConfig config = tiny_config();
  const auto models = tiny_models();
  auto factory = [models] { return std::make_unique<SyntheticPairMaker>(models); };
  const std::string one = testing::fresh_test_dir("generator_threads1");
  const std::string two = testing::fresh_test_dir("generator_threads2");
  const RunReport a = run_shards(synthetic_shard_plan(config), factory, one, quiet({0, 2}, 1));
  const RunReport b = run_shards(synthetic_shard_plan(config), factory, two, quiet({0, 2}, 2));
  EXPECT_EQ(a.pairs_written, 12);
  EXPECT_EQ(b.pairs_written, 12);
  EXPECT_EQ(a.rejected.total(), b.rejected.total());
  for (int64_t k = 0; k < 2; ++k) {
    const std::string split = config.split_of(k);
    const std::string x = testing::read_bytes(shard_file_path(one, split, k));
    const std::string y = testing::read_bytes(shard_file_path(two, split, k));
    ASSERT_GT(x.size(), 10000u);
    EXPECT_TRUE(x == y) << "shard " << k << " differs between 1 and 2 threads";
  }
  // Shard 1 alone (another node's --shards 1:2) is the same file too.
  const std::string alone = testing::fresh_test_dir("generator_alone");
  run_shards(synthetic_shard_plan(config), factory, alone, quiet({1, 2}, 2));
  EXPECT_TRUE(testing::read_bytes(shard_file_path(alone, "val", 1)) ==
              testing::read_bytes(shard_file_path(one, "val", 1)));
}

// The shards record the mapping file's content (CRC-32), not only its path: after an edit of
// the mapping, the plan's config differs, so a rerun into the same directory refuses the old
// shards (ShardRunner.ShardsOfAnotherConfigAreNotOverwritten) instead of keeping them.
TEST(Generator, ShardConfigRecordsTheMappingFilesContent) {
  const std::string dir = testing::fresh_test_dir("generator_mapping_record");
  const std::string mapping = dir + "/hand.yaml";
  std::filesystem::copy_file(std::string(TT_SOURCE_DIR) + "/configs/robots/shadow_e_right.yaml", mapping);
  const std::string text = "seed: 5\nnum_shards: 1\nsamples_per_shard: 2\nsplit: {fractions: {train: 1}}\n"
                           "robot: {mapping: hand.yaml}\n";
  const std::string before = synthetic_shard_plan(parse_dataset_config(text, "d.yaml", dir)).generator_config;
  EXPECT_EQ(before.rfind(text, 0), 0u) << "the config text comes first";
  EXPECT_NE(before.find("\n# input: mapping hand.yaml, "), std::string::npos) << before;
  EXPECT_EQ(before.find("# input: robot"), std::string::npos) << "builtin: models have no file";
  std::ofstream(mapping, std::ios::app) << "# an edit\n";
  const std::string after = synthetic_shard_plan(parse_dataset_config(text, "d.yaml", dir)).generator_config;
  EXPECT_NE(after, before);
  std::filesystem::remove(mapping);
  const std::string msg = [&] {
    try {
      synthetic_shard_plan(parse_dataset_config(text, "d.yaml", dir));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(msg.find("hand.yaml"), std::string::npos) << msg;
}

TEST(Generator, PairsAreConsistent) {
  const DatasetConfig config = tiny_config();
  SyntheticPairMaker maker(tiny_models());
  const auto limits = shadow_release_joint_limits();
  for (int64_t i = 0; i < 6; ++i) {
    SCOPED_TRACE(i);
    Pair pair = make_empty_pair();
    const SlotOutcome outcome = maker.make(0, i, &pair);
    ASSERT_TRUE(outcome.accepted);
    EXPECT_EQ(pair.seed, candidate_seed(config.seed, 0, i, int(pair.attempts) - 1));
    EXPECT_EQ(int64_t(pair.attempts), 1 + outcome.rejected.total());
    EXPECT_EQ(pair.origin, PairOrigin::kSynthetic);
    // Both crops show a hand: foreground below the +1 background, values in [-1, 1].
    for (const cv::Mat1f* crop : {&pair.human_crop, &pair.robot_crop}) {
      double lo = 0, hi = 0;
      cv::minMaxLoc(*crop, &lo, &hi);
      EXPECT_GE(lo, -1.0);
      EXPECT_LE(hi, 1.0);
      EXPECT_GT(cv::countNonZero(*crop < 1.0f), 300);
    }
    // Joints inside the release limits; fingertips close to their goals.
    for (int j = 0; j < kPairNumJoints; ++j) {
      EXPECT_GE(pair.joints_rad[j], limits.lower_rad[j] - 1e-5) << j;
      EXPECT_LE(pair.joints_rad[j], limits.upper_rad[j] + 1e-5) << j;
    }
    for (float e : pair.retarget_tip_error_m) EXPECT_LE(e, 1e-3f * float(config.retarget.reject_tip_error_mm));
    // Robot keypoints fall on the robot: inside the crop, on a foreground pixel or next to one.
    for (const Eigen::Vector2f& k : pair.robot_keypoints_px) {
      ASSERT_TRUE(k.x() >= 0 && k.x() < 96 && k.y() >= 0 && k.y() < 96) << k.transpose();
      const int u = int(std::lround(k.x())), v = int(std::lround(k.y()));
      float nearest = 1.0f;
      for (int dv = -2; dv <= 2; ++dv)
        for (int du = -2; du <= 2; ++du)
          nearest = std::min(nearest, pair.robot_crop(std::clamp(v + dv, 0, 95), std::clamp(u + du, 0, 95)));
      EXPECT_LT(nearest, 1.0f) << "keypoint " << k.transpose() << " is on the background";
    }
    // Human keypoints in front of the forearm camera, 0.15..0.6 m away; the sampled pose recorded.
    for (const Eigen::Vector3f& p : pair.human_keypoints_camera_m) {
      EXPECT_GT(p.z(), 0.15f);
      EXPECT_LT(p.z(), 0.6f);
    }
    const HandSample hand = sample_hand(config.pose_sampler, pair.seed);
    EXPECT_EQ(pair.hand_scale, hand.pose.scale);
    EXPECT_EQ(pair.hand_angles_rad, effective_hand_angles(hand.pose));
    const Eigen::Matrix4d expected_camera = frontal_robot_camera().T_world_camera.matrix();
    EXPECT_EQ(pair.T_world_robot_camera.matrix(), expected_camera);
  }
}

TEST(Generator, WindowRenderCropsLikeTheFullFrame) {
  // The generator renders only the window around the hand; the same candidate through the full
  // sensor frame (render, noise, crop) must give the same crop, bit for bit.
  const DatasetConfig config = tiny_config();
  const auto models = tiny_models();
  SyntheticPairMaker maker(models);
  DepthRendererOptions options;
  options.cull_back_faces = config.human_cull_back_faces;
  DepthRenderer renderer(options);
  for (int64_t i = 0; i < 3; ++i) {
    Pair pair = make_empty_pair();
    maker.make(1, i, &pair);
    const HandSample hand = sample_hand(config.pose_sampler, pair.seed);
    PosedHand posed;
    pose_human_hand(*models->human, hand.pose, &posed);
    const Camera camera = forearm_human_camera(Eigen::Isometry3d::Identity(), hand.camera_mount);
    ASSERT_TRUE(config.human_forearm);
    TriangleMesh forearm;
    make_forearm_mesh(config.forearm, hand.pose.scale, &forearm);
    cv::Mat1f frame = renderer.render_mm(camera, {MeshInstance{&posed.mesh, Eigen::Isometry3f::Identity()},
                                                  MeshInstance{&forearm, Eigen::Isometry3f::Identity()}});
    apply_sensor_noise(config.sensor_noise, camera.intrinsics, {0, 0},
                       derive_sample_seed(pair.seed, 0x6E6F697365ull, 0), &frame);
    const CropResult crop = crop_hand(frame, config.human_crop);
    ASSERT_TRUE(crop.found);
    EXPECT_EQ(cv::countNonZero(crop.image != pair.human_crop), 0) << "sample " << i;
  }
}

TEST(Generator, HumanBackFaceCullingKeepsTheImageForSampledHands) {
  // human.cull_back_faces (default on) assumes the forearm camera never looks into the WebXR
  // hand's open wrist (drawn with the forearm, a closed mesh, as the generator does): then back
  // faces are always hidden behind front faces and skipping them changes no pixel (up to edge-on faces at the silhouette and LBS self-intersections).
  const DatasetConfig config = tiny_config();
  ASSERT_TRUE(config.human_cull_back_faces);
  const auto models = tiny_models();
  DepthRendererOptions culled_options;
  culled_options.cull_back_faces = true;
  DepthRenderer plain, culled(culled_options);
  int silhouette_px = 0, value_px = 0, foreground_px = 0;
  for (int i = 0; i < 40; ++i) {
    const HandSample hand = sample_hand(config.pose_sampler, derive_sample_seed(77, 0, uint64_t(i)));
    PosedHand posed;
    pose_human_hand(*models->human, hand.pose, &posed);
    const Camera camera = forearm_human_camera(Eigen::Isometry3d::Identity(), hand.camera_mount);
    TriangleMesh forearm;
    make_forearm_mesh(config.forearm, hand.pose.scale, &forearm);
    const std::vector<MeshInstance> meshes = {MeshInstance{&posed.mesh, Eigen::Isometry3f::Identity()},
                                              MeshInstance{&forearm, Eigen::Isometry3f::Identity()}};
    const cv::Mat1f a = plain.render_mm(camera, meshes), b = culled.render_mm(camera, meshes);
    silhouette_px += cv::countNonZero((a > 0) != (b > 0));
    value_px += cv::countNonZero(cv::abs(a - b) > 0.5f);
    foreground_px += cv::countNonZero(a > 0);
  }
  ASSERT_GT(foreground_px, 40 * 2000);
  EXPECT_LE(silhouette_px, 5) << "the camera sees into the hand mesh: turn human.cull_back_faces off";
  EXPECT_LE(value_px, 10);
}

TEST(Generator, ConfigErrorsNameTheKey) {
  const std::string base = std::string(TT_SOURCE_DIR) + "/configs/dataset";
  auto error = [&](const std::string& text) {
    try {
      parse_dataset_config(text, "bad.yaml", base);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string head = "num_shards: 10\nsamples_per_shard: 5\nrobot: {mapping: ../robots/shadow_e_right.yaml}\n";
  EXPECT_NE(error(head + "split: {fractions: {train: 0.8, val: 0.1, test: 0.2}}\n").find("sum to 1.1"), std::string::npos);
  EXPECT_NE(error(head + "split: {ranges: {train: [0, 8], val: [8, 9], test: [9, 11]}}\n").find("expected num_shards = 10"), std::string::npos);
  EXPECT_NE(error(head + "split: {ranges: {train: [0, 8], val: [9, 10]}}\n").find("starts at shard 9"), std::string::npos);
  EXPECT_NE(error(head + "split: {fractions: {train: 1}}\nsamples_per_shrad: 3\n").find("samples_per_shard"), std::string::npos);
  EXPECT_NE(error(head + "split: {}\n").find("exactly one of"), std::string::npos);
  EXPECT_NE(error("num_shards: 10\nsamples_per_shard: 5\nsplit: {fractions: {train: 1}}\n"
                  "robot: {mapping: ../robots/shadow_e_right.yaml, primitive_segments: 2}\n")
                .find("primitive_segments = 2, expected >= 3"), std::string::npos);
  EXPECT_NE(error(head + "split: {fractions: {train: 1}}\nhuman_crop: {output_size_px: 64}\n").find("must be 96"), std::string::npos);
  EXPECT_NE(error(head + "split: {fractions: {train: 1}}\nhuman: {forearm: {wrist_width_m: -0.05}}\n")
                .find("human.forearm): wrist_width_m = -0.05, expected a finite size > 0"), std::string::npos);
  EXPECT_NE(error(head + "split: {fractions: {train: 1}}\nhuman: {forearm: {lenght_m: 0.2}}\n").find("length_m"),
            std::string::npos);
  const DatasetConfig no_forearm = parse_dataset_config(
      head + "split: {fractions: {train: 1}}\nhuman: {forearm: {enabled: false, length_m: 0.2}}\n", "ok.yaml", base);
  EXPECT_FALSE(no_forearm.human_forearm);
  EXPECT_EQ(no_forearm.forearm.length_m, 0.2);
  const DatasetConfig ok = parse_dataset_config(head + "split: {ranges: {train: [0, 8], val: [8, 9], test: [9, 10]}}\n", "ok.yaml", base);
  EXPECT_STREQ(ok.split_of(7), "train");
  EXPECT_STREQ(ok.split_of(8), "val");
  EXPECT_STREQ(ok.split_of(9), "test");
  EXPECT_EQ(ok.mapping_path, std::string(TT_SOURCE_DIR) + "/configs/robots/shadow_e_right.yaml");
  const DatasetConfig fractions = parse_dataset_config(head + "split: {fractions: {train: 0.8, val: 0.1, test: 0.1}}\n", "ok.yaml", base);
  EXPECT_EQ(fractions.split_ranges[0].end, 8);
  EXPECT_EQ(fractions.split_ranges[1].end, 9);
  EXPECT_EQ(fractions.split_ranges[2].end, 10);
}

TEST(Generator, ShippedConfigsLoad) {
  for (const char* name : {"demo.yaml", "paper.yaml"}) {
    const DatasetConfig config = load_dataset_config(std::string(TT_SOURCE_DIR) + "/configs/dataset/" + name);
    EXPECT_GT(config.total_samples(), 0) << name;
  }
  EXPECT_EQ(load_dataset_config(std::string(TT_SOURCE_DIR) + "/configs/dataset/paper.yaml").total_samples(), 400000);
}

}  // namespace
}  // namespace transteleop
