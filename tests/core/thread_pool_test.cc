#include "core/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <vector>

namespace transteleop {
namespace {

TEST(ThreadPoolTest, ParallelForCoversEveryIndexOnceWithStaticRanges) {
  for (int threads : {1, 2, 3}) {
    ThreadPool pool(threads);
    for (int64_t n : {0, 1, 2, 7, 1000}) {
      std::vector<int> hits(n, 0);
      std::vector<int> owner(n, -1);
      pool.parallel_for(n, [&](int64_t b, int64_t e, int t) {
        for (int64_t i = b; i < e; ++i) {
          ++hits[i];
          owner[i] = t;
        }
      });
      for (int64_t i = 0; i < n; ++i) EXPECT_EQ(hits[i], 1);
      // Static split: index i belongs to thread floor(i * threads / n) ranges, monotone.
      for (int64_t i = 1; i < n; ++i) EXPECT_LE(owner[i - 1], owner[i]);
    }
  }
}

TEST(ThreadPoolTest, RunOnAllUsesEveryThreadAndManyCallsSucceed) {
  ThreadPool pool(2);
  std::atomic<int> mask{0};
  for (int k = 0; k < 2000; ++k) pool.run_on_all([&](int t) { mask |= 1 << t; });
  EXPECT_EQ(mask.load(), 3);
}

}  // namespace
}  // namespace transteleop
