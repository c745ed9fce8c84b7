#include "train/data/batch_loader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "tests/train/data/data_test_util.h"
#include "train/data/sample_order.h"

namespace transteleop {
namespace {

using testing::fresh_data_test_dir;
using testing::write_test_dataset;
using Storage = PairDatasetOptions::Storage;

// 23 + 17 + 9 = 49 train samples over three shards (a val shard in between).
std::string standard_dataset() {
  static const std::string dir = [] {
    const std::string d = fresh_data_test_dir("loader");
    write_test_dataset(d, {{"train", 23}, {"val", 5}, {"train", 17}, {"train", 9}});
    return d;
  }();
  return dir;
}

PairDatasetOptions storage(Storage s) {
  PairDatasetOptions o;
  o.storage = s;
  return o;
}

BatchLoaderOptions augmented(int64_t batch_size, bool drop_last) {
  BatchLoaderOptions o;
  o.batch_size = batch_size;
  o.drop_last = drop_last;
  o.seed = 17;
  o.augmentation.depth_jitter = true;
  o.augmentation.rotation = true;
  return o;
}

// A batch flattened to compare across rank counts: per sample, all its values.
struct Flat {
  std::vector<float> human, robot, alpha, joints;
  std::vector<int64_t> index;
  void append(const Batch& b) {
    human.insert(human.end(), b.human.data(), b.human.data() + b.human.size());
    robot.insert(robot.end(), b.robot.data(), b.robot.data() + b.robot.size());
    alpha.insert(alpha.end(), b.alpha.data(), b.alpha.data() + b.alpha.size());
    joints.insert(joints.end(), b.joints.data(), b.joints.data() + b.joints.size());
    index.insert(index.end(), b.sample_index.begin(), b.sample_index.end());
  }
  bool operator==(const Flat&) const = default;
};

std::vector<Flat> run(const PairDataset& dataset, const BatchLoaderOptions& o, int64_t batches,
                      BatchPosition start = {}) {
  BatchLoader loader(dataset, o, start);
  std::vector<Flat> out;
  Batch batch;
  for (int64_t k = 0; k < batches; ++k) {
    loader.next(&batch);
    out.emplace_back();
    out.back().append(batch);
  }
  return out;
}

TEST(SampleOrderTest, EpochOrderIsASeededPermutation) {
  std::vector<int64_t> a, b, c, d, id(1000);
  std::iota(id.begin(), id.end(), 0);
  epoch_order(1000, 5, 0, true, &a);
  std::vector<int64_t> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, id);
  EXPECT_NE(a, id);
  epoch_order(1000, 5, 0, true, &b);
  EXPECT_EQ(a, b);
  epoch_order(1000, 5, 1, true, &c);  // another epoch
  EXPECT_NE(a, c);
  epoch_order(1000, 6, 0, true, &d);  // another seed
  EXPECT_NE(a, d);
  epoch_order(1000, 5, 0, false, &d);
  EXPECT_EQ(d, id);
  // Every position gets many different samples over epochs (no fixed points by construction).
  std::set<int64_t> first;
  for (int e = 0; e < 50; ++e) {
    epoch_order(1000, 5, e, true, &a);
    first.insert(a[0]);
  }
  EXPECT_GT(first.size(), 40u);
  epoch_order(0, 5, 0, true, &a);
  EXPECT_TRUE(a.empty());
  epoch_order(1, 5, 0, true, &a);
  EXPECT_EQ(a, std::vector<int64_t>{0});
}

TEST(SampleOrderTest, WindowedOrderIsASeededPermutationOverFewBlocksAtATime) {
  const std::vector<int64_t> counts = {150, 0, 64, 7, 200};  // blocks of 64: 3 + 0 + 1 + 1 + 4
  const int64_t n = 421;
  std::vector<int64_t> a, b, id(n);
  std::iota(id.begin(), id.end(), 0);
  epoch_order_windowed(counts, 64, 3, 5, 0, &a);
  std::vector<int64_t> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, id);
  epoch_order_windowed(counts, 64, 3, 5, 0, &b);
  EXPECT_EQ(a, b);
  epoch_order_windowed(counts, 64, 3, 5, 1, &b);
  EXPECT_NE(a, b);
  epoch_order_windowed(counts, 64, 3, 6, 0, &b);
  EXPECT_NE(a, b);
  // Block of a sample: (shard start, offset / 64).
  const std::vector<int64_t> starts = {0, 150, 150, 214, 221};
  auto block_of = [&](int64_t g) {
    int s = 4;
    while (starts[size_t(s)] > g) --s;
    return std::pair<int, int64_t>(s, (g - starts[size_t(s)]) / 64);
  };
  // Each window of 3 blocks is a run of consecutive positions touching exactly 3 blocks, and
  // within it the samples are shuffled (not in block order).
  std::set<std::pair<int, int64_t>> window, all;
  size_t in_window = 0, windows = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const auto blk = block_of(a[i]);
    if (!window.count(blk) && window.size() == 3) {
      ++windows;
      window.clear();
    }
    EXPECT_TRUE(window.count(blk) || !all.count(blk)) << "block revisited after its window";
    window.insert(blk);
    all.insert(blk);
    ++in_window;
  }
  EXPECT_EQ(all.size(), 9u);
  EXPECT_EQ(windows, 2u);  // 3 full windows: 2 switches
  EXPECT_FALSE(std::is_sorted(a.begin(), a.begin() + 64));
}

TEST(SampleOrderTest, RankSlicesPartitionTheBatchFirstRanksTakeTheExtra) {
  for (int64_t size : {0, 1, 7, 10, 32, 33}) {
    for (int ranks : {1, 2, 3, 4, 5}) {
      int64_t next = 0;
      for (int r = 0; r < ranks; ++r) {
        const RankSlice s = rank_slice(size, r, ranks);
        EXPECT_EQ(s.offset, next);
        EXPECT_EQ(s.count, size / ranks + (r < size % ranks ? 1 : 0));
        next += s.count;
      }
      EXPECT_EQ(next, size);
    }
  }
  EXPECT_EQ(steps_per_epoch(49, 10, true), 4);
  EXPECT_EQ(steps_per_epoch(49, 10, false), 5);
  EXPECT_EQ(steps_per_epoch(50, 10, false), 5);
}

TEST(BatchLoaderTest, BatchesHoldTheDatasetSamplesWithTheirAlphaMaps) {
  PairDataset dataset(standard_dataset(), storage(Storage::kRam));
  ASSERT_EQ(dataset.size(), 49);
  BatchLoaderOptions o = augmented(10, false);
  o.augment = false;
  BatchLoader loader(dataset, o);
  EXPECT_EQ(loader.steps_per_epoch(), 5);
  Batch batch;
  std::vector<int64_t> seen;
  Pair scratch = make_empty_pair();
  for (int64_t s = 0; s < 5; ++s) {
    EXPECT_EQ(loader.position(), (BatchPosition{0, s}));
    EXPECT_EQ(loader.next(&batch), (BatchPosition{0, s}));
    ASSERT_EQ(batch.size(), s < 4 ? 10 : 9);
    EXPECT_EQ(batch.human.shape(), (Shape{int(batch.size()), 1, 96, 96}));
    EXPECT_EQ(batch.joints.shape(), (Shape{int(batch.size()), 22}));
    EXPECT_EQ(batch.global_offset, 0);
    EXPECT_EQ(batch.global_size, batch.size());
    for (int i = 0; i < batch.size(); ++i) {
      const int64_t g = batch.sample_index[size_t(i)];
      seen.push_back(g);
      const SampleView v = dataset.sample(g, &scratch);
      const size_t px = sizeof(float) * kCropPixels;
      EXPECT_EQ(std::memcmp(batch.human.data() + i * kCropPixels, v.human, px), 0);
      EXPECT_EQ(std::memcmp(batch.robot.data() + i * kCropPixels, v.robot, px), 0);
      const cv::Mat1f alpha = alpha_map(*v.robot_keypoints_px);
      EXPECT_EQ(std::memcmp(batch.alpha.data() + i * kCropPixels, alpha.ptr<float>(0), px), 0);
      EXPECT_EQ(std::memcmp(batch.joints.data() + i * 22, v.joints_rad, 22 * sizeof(float)), 0);
    }
  }
  EXPECT_EQ(loader.position(), (BatchPosition{1, 0}));
  std::sort(seen.begin(), seen.end());
  std::vector<int64_t> all(49);
  std::iota(all.begin(), all.end(), 0);
  EXPECT_EQ(seen, all);  // one epoch visits every sample once
}

TEST(BatchLoaderTest, AugmentationTouchesOnlyTheHumanImage) {
  PairDataset dataset(standard_dataset(), storage(Storage::kRam));
  BatchLoaderOptions plain = augmented(8, true);
  plain.augment = false;
  const std::vector<Flat> a = run(dataset, augmented(8, true), 7);
  const std::vector<Flat> b = run(dataset, plain, 7);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].index, b[k].index);
    EXPECT_EQ(a[k].robot, b[k].robot);
    EXPECT_EQ(a[k].alpha, b[k].alpha);
    EXPECT_EQ(a[k].joints, b[k].joints);
    EXPECT_NE(a[k].human, b[k].human);
  }
}

TEST(BatchLoaderTest, OneRankAndSeveralRanksSeeTheSameGlobalBatches) {
  PairDataset dataset(standard_dataset(), storage(Storage::kRam));
  for (bool drop_last : {false, true}) {
    const BatchLoaderOptions one = augmented(10, drop_last);
    const int64_t batches = 2 * steps_per_epoch(49, 10, drop_last) + 1;  // over epoch boundaries
    const std::vector<Flat> want = run(dataset, one, batches);
    for (int ranks : {2, 3}) {
      std::vector<std::unique_ptr<BatchLoader>> loaders;
      for (int r = 0; r < ranks; ++r) {
        BatchLoaderOptions o = one;
        o.rank = r;
        o.num_ranks = ranks;
        loaders.push_back(std::make_unique<BatchLoader>(dataset, o));
      }
      Batch batch;
      for (int64_t k = 0; k < batches; ++k) {
        Flat got;
        int64_t offset = 0;
        for (int r = 0; r < ranks; ++r) {
          loaders[r]->next(&batch);
          EXPECT_EQ(batch.global_offset, offset);
          EXPECT_EQ(batch.global_size, int64_t(want[k].index.size()));
          offset += batch.size();
          got.append(batch);
        }
        ASSERT_TRUE(got == want[k]) << ranks << " ranks, batch " << k << ", drop_last " << drop_last;
      }
    }
  }
}

TEST(BatchLoaderTest, ResumeAtAPositionGivesTheBatchesOfTheStraightRun) {
  PairDataset dataset(standard_dataset(), storage(Storage::kRam));
  const BatchLoaderOptions o = augmented(6, true);  // 8 steps per epoch
  const std::vector<Flat> straight = run(dataset, o, 24);
  const std::vector<Flat> resumed = run(dataset, o, 9, {1, 3});  // batch 11 on
  for (size_t k = 0; k < resumed.size(); ++k)
    ASSERT_TRUE(resumed[k] == straight[11 + k]) << "batch " << 11 + k;
  // Epochs differ (order and augmentation).
  EXPECT_FALSE(straight[0] == straight[8]);
  // seek() on a running loader, backwards and forwards.
  BatchLoader loader(dataset, o);
  Batch batch;
  for (int k = 0; k < 5; ++k) loader.next(&batch);
  loader.seek({0, 2});
  EXPECT_EQ(loader.position(), (BatchPosition{0, 2}));
  for (int k = 2; k < 12; ++k) {
    EXPECT_EQ(loader.next(&batch), (BatchPosition{k / 8, k % 8}));
    Flat f;
    f.append(batch);
    ASSERT_TRUE(f == straight[size_t(k)]) << "batch " << k;
  }
  loader.seek({2, 7});
  loader.next(&batch);
  Flat f;
  f.append(batch);
  EXPECT_TRUE(f == straight[23]);  // the last step of epoch 2
  EXPECT_EQ(loader.position(), (BatchPosition{3, 0}));
}

TEST(BatchLoaderTest, PrefetchDepthAndStorageModeDoNotChangeTheBatches) {
  PairDataset ram(standard_dataset(), storage(Storage::kRam));
  PairDataset stream(standard_dataset(), storage(Storage::kStream));
  ASSERT_TRUE(ram.in_ram());
  ASSERT_FALSE(stream.in_ram());
  EXPECT_EQ(ram.fingerprint(), stream.fingerprint());
  BatchLoaderOptions o = augmented(7, false);
  const std::vector<Flat> want = run(ram, o, 10);
  EXPECT_TRUE(run(stream, o, 10) == want);
  o.prefetch = 1;
  EXPECT_TRUE(run(stream, o, 10) == want);
  o.prefetch = 4;
  EXPECT_TRUE(run(ram, o, 10) == want);
}

TEST(BatchLoaderTest, WindowedOrderStreamsEachBlockOnceAndMatchesRam) {
  const std::string dir = fresh_data_test_dir("loader_window");
  write_test_dataset(dir, {{"train", 150}, {"train", 100}, {"train", 70}});  // 3 + 2 + 2 blocks
  PairDatasetOptions so = storage(Storage::kStream);
  so.stream_cache_blocks = 2;
  BatchLoaderOptions o = augmented(16, true);
  o.shuffle_window_blocks = 2;
  const int64_t steps = 320 / 16;
  {
    PairDataset stream(dir, so);
    PairDataset ram(dir, storage(Storage::kRam));
    EXPECT_TRUE(run(stream, o, steps) == run(ram, o, steps));
    // Every block once in the epoch, plus the next epoch's first window that the worker has
    // prepared ahead (at most 2 blocks).
    EXPECT_GE(stream.blocks_read(), 7);
    EXPECT_LE(stream.blocks_read(), 9);
    EXPECT_EQ(ram.blocks_read(), 0);
  }
  // The uniform permutation with the same small cache reads blocks over and over.
  PairDataset stream(dir, so);
  o.shuffle_window_blocks = 0;
  o.prefetch = 1;
  run(stream, o, 4);  // 64 samples, up to 80 with the batch prepared ahead
  EXPECT_GT(stream.blocks_read(), 30);
}

TEST(BatchLoaderTest, DamagedShardSurfacesInTheCallerNamingShardAndSample) {
  const std::string dir = fresh_data_test_dir("loader_damaged");
  write_test_dataset(dir, {{"train", 30}, {"train", 30}});
  const std::string path = dir + "/train/shard-00001.h5";
  testing::flip_middle_bytes(path);
  PairDataset dataset(dir, storage(Storage::kStream));  // streaming: found only when read
  BatchLoaderOptions o = augmented(4, true);
  o.shuffle = false;  // shard 1 comes second: some good batches first
  BatchLoader loader(dataset, o);
  Batch batch;
  int good = 0;
  std::string message;
  try {
    for (; good < 15; ++good) loader.next(&batch);
  } catch (const Error& e) {
    message = e.what();
  }
  ASSERT_FALSE(message.empty()) << "no error over the whole epoch";
  EXPECT_GE(good, 7);  // shard 0's 30 samples come through
  EXPECT_NE(message.find("shard '" + path + "'"), std::string::npos) << message;
  EXPECT_NE(message.find("sample "), std::string::npos) << message;
  EXPECT_NE(message.find("epoch 0 step "), std::string::npos) << message;
  // It stays failed; the destructor still joins cleanly.
  EXPECT_THROW(loader.next(&batch), Error);
}

TEST(BatchLoaderTest, TooSmallForOneBatchIsAClearError) {
  PairDataset dataset(standard_dataset(), storage(Storage::kRam));
  BatchLoaderOptions o;
  o.batch_size = 50;
  try {
    BatchLoader loader(dataset, o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("49 samples, fewer than one batch of 50"), std::string::npos)
        << e.what();
  }
  o.drop_last = false;
  BatchLoader loader(dataset, o);
  EXPECT_EQ(loader.steps_per_epoch(), 1);
}

}  // namespace
}  // namespace transteleop
