// The sharded run (dataset/shard_runner.h) with makers built here, and the synthetic pipeline
// (dataset/generator.h) end to end on a tiny config.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>

#include "dataset/shard_reader.h"
#include "dataset/shard_runner.h"
#include "render/error.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop {
namespace {

namespace fs = std::filesystem;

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

RunOptions quiet(ShardRange range, int threads) {
  RunOptions options;
  options.shards = range;
  options.threads = threads;
  options.log = nullptr;
  return options;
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
