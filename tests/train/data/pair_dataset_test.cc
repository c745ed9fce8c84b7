#include "train/data/pair_dataset.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "core/error.h"
#include "dataset/shard_reader.h"
#include "tests/train/data/data_test_util.h"

namespace transteleop {
namespace {

using testing::fresh_data_test_dir;
using testing::test_pair;
using testing::test_sample_seed;
using testing::write_test_dataset;
using Storage = PairDatasetOptions::Storage;

PairDatasetOptions with(const std::string& split, Storage storage) {
  PairDatasetOptions o;
  o.split = split;
  o.storage = storage;
  return o;
}

bool same_crop(const float* a, const cv::Mat1f& b) {
  return std::memcmp(a, b.ptr<float>(0), kCropPixels * sizeof(float)) == 0;
}

TEST(PairDatasetTest, SelectsTheSplitInShardOrderAndReadsEverySampleInBothModes) {
  const std::string dir = fresh_data_test_dir("select");
  write_test_dataset(dir, {{"train", 5}, {"train", 70}, {"val", 4}, {"test", 3}, {"train", 2}});
  for (Storage storage : {Storage::kRam, Storage::kStream}) {
    PairDataset train(dir, with("train", storage));
    EXPECT_EQ(train.in_ram(), storage == Storage::kRam);
    ASSERT_EQ(train.size(), 77);
    ASSERT_EQ(train.shards().size(), 3u);
    EXPECT_EQ(train.shards()[0].relative_path, "train/shard-00000.h5");
    EXPECT_EQ(train.shards()[1].first, 5);
    EXPECT_EQ(train.shards()[2].shard_index, 4);
    EXPECT_EQ(train.shards()[2].first, 75);
    Pair scratch = make_empty_pair();
    for (int64_t g = 0; g < train.size(); ++g) {
      int64_t local = 0;
      const DatasetShard& shard = train.shard_of(g, &local);
      const Pair want = test_pair(test_sample_seed(shard.shard_index, local));
      const SampleView v = train.sample(g, &scratch);
      ASSERT_TRUE(same_crop(v.human, want.human_crop)) << g;
      ASSERT_TRUE(same_crop(v.robot, want.robot_crop)) << g;
      for (int j = 0; j < kPairNumJoints; ++j) ASSERT_EQ(v.joints_rad[j], want.joints_rad[j]);
      for (int k = 0; k < kPairNumRobotKeypoints; ++k)
        ASSERT_EQ((*v.robot_keypoints_px)[k], want.robot_keypoints_px[k]);
    }
    PairDataset val(dir, with("val", storage));
    EXPECT_EQ(val.size(), 4);
    EXPECT_EQ(val.shards()[0].shard_index, 2);
  }
}

TEST(PairDatasetTest, AutoStorageFollowsTheBudget) {
  const std::string dir = fresh_data_test_dir("budget");
  write_test_dataset(dir, {{"train", 10}});
  PairDatasetOptions o;
  o.ram_budget_bytes = 10 * kRamBytesPerSample;
  EXPECT_TRUE(PairDataset(dir, o).in_ram());
  o.ram_budget_bytes = 10 * kRamBytesPerSample - 1;
  EXPECT_FALSE(PairDataset(dir, o).in_ram());
}

TEST(PairDatasetTest, FingerprintIdentifiesTheData) {
  const std::string a = fresh_data_test_dir("fp_a"), b = fresh_data_test_dir("fp_b");
  write_test_dataset(a, {{"train", 6}, {"val", 3}});
  write_test_dataset(b, {{"train", 6}, {"val", 3}});
  const std::string fa = PairDataset(a, with("train", Storage::kStream)).fingerprint();
  EXPECT_EQ(fa.size(), 16u);
  EXPECT_EQ(fa, PairDataset(a, with("train", Storage::kRam)).fingerprint());
  EXPECT_EQ(fa, PairDataset(b, with("train", Storage::kStream)).fingerprint());  // same bytes
  EXPECT_NE(fa, PairDataset(a, with("val", Storage::kStream)).fingerprint());
  // One sample more changes it; so does another config.
  const std::string c = fresh_data_test_dir("fp_c"), d = fresh_data_test_dir("fp_d");
  write_test_dataset(c, {{"train", 7}, {"val", 3}});
  write_test_dataset(d, {{"train", 6}, {"val", 3}}, "seed: 2\n");
  EXPECT_NE(fa, PairDataset(c, with("train", Storage::kStream)).fingerprint());
  EXPECT_NE(fa, PairDataset(d, with("train", Storage::kStream)).fingerprint());
}

void expect_error(const std::string& dir, const PairDatasetOptions& o,
                  const std::vector<std::string>& parts) {
  try {
    PairDataset dataset(dir, o);
    ADD_FAILURE() << "no error for " << dir;
  } catch (const Error& e) {
    for (const std::string& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what() << "\nlacks: " << p;
  }
}

TEST(PairDatasetTest, ClearErrorsForMissingSplitsDirectoriesAndMixedConfigs) {
  const std::string dir = fresh_data_test_dir("errors");
  write_test_dataset(dir, {{"train", 3}, {"val", 2}});
  expect_error(dir, with("test", Storage::kAuto),
               {dir, "no shard of split 'test'", "'train', 'val'"});
  expect_error(dir + "/nowhere", {}, {dir + "/nowhere", "does not exist"});
  const std::string empty = fresh_data_test_dir("errors_empty");
  expect_error(empty, {}, {empty, "no shards"});

  // A shard of another config copied in.
  const std::string other = fresh_data_test_dir("errors_other");
  write_test_dataset(other, {{"train", 1}, {"train", 1}, {"train", 2}}, "seed: 9\n");
  std::filesystem::copy_file(other + "/train/shard-00002.h5", dir + "/train/shard-00002.h5");
  expect_error(dir, {}, {dir, "shard-00002.h5", "different generator configs"});

  // The same shard twice (folders merged twice).
  const std::string twice = fresh_data_test_dir("errors_twice");
  write_test_dataset(twice, {{"train", 2}, {"val", 2}});
  std::filesystem::copy_file(twice + "/train/shard-00000.h5", twice + "/val/shard-00000.h5");
  expect_error(twice, {}, {twice, "shard index 0 appears twice"});

  // Something that is not a shard.
  const std::string junk = fresh_data_test_dir("errors_junk");
  write_test_dataset(junk, {{"train", 2}});
  std::ofstream(junk + "/train/notes.h5") << "not hdf5";
  expect_error(junk, {}, {"notes.h5", "not a readable shard"});
}

TEST(PairDatasetTest, DamagedShardFailsRamLoadingNamingShardAndSample) {
  const std::string dir = fresh_data_test_dir("damaged");
  write_test_dataset(dir, {{"train", 40}, {"train", 40}});
  const std::string path = dir + "/train/shard-00001.h5";
  testing::flip_middle_bytes(path);
  expect_error(dir, with("train", Storage::kRam), {"shard '" + path + "'", "sample "});
}

}  // namespace
}  // namespace transteleop
