#include "train/data/sample_order.h"

#include <algorithm>
#include <numeric>
#include <utility>

#include "core/error.h"
#include "train/data/seeding.h"

namespace transteleop {

namespace {
constexpr uint64_t kShuffleTag = 0x53485546464C45ull;  // "SHUFFLE"
}

void epoch_order(int64_t n, uint64_t seed, int64_t epoch, bool shuffle, std::vector<int64_t>* order) {
  TT_CHECK(n >= 0 && epoch >= 0, "n ", n, ", epoch ", epoch);
  order->resize(size_t(n));
  std::iota(order->begin(), order->end(), int64_t{0});
  if (!shuffle) return;
  SplitMix64 rng(mix_seed(seed, uint64_t(epoch), kShuffleTag));
  for (int64_t i = n - 1; i > 0; --i) {
    const int64_t j = int64_t(rng.below(uint64_t(i) + 1));
    std::swap((*order)[size_t(i)], (*order)[size_t(j)]);
  }
}

void epoch_order_windowed(const std::vector<int64_t>& shard_counts, int64_t block,
                          int64_t window_blocks, uint64_t seed, int64_t epoch,
                          std::vector<int64_t>* order) {
  TT_CHECK(block >= 1 && window_blocks >= 1 && epoch >= 0, "block ", block, ", window ",
           window_blocks, ", epoch ", epoch);
  // Blocks as (first sample, size), in dataset order.
  std::vector<std::pair<int64_t, int64_t>> blocks;
  int64_t first = 0;
  for (int64_t count : shard_counts) {
    for (int64_t b = 0; b < count; b += block) blocks.emplace_back(first + b, std::min(block, count - b));
    first += count;
  }
  SplitMix64 rng(mix_seed(seed, uint64_t(epoch), kShuffleTag + 1));
  for (int64_t i = int64_t(blocks.size()) - 1; i > 0; --i)
    std::swap(blocks[size_t(i)], blocks[size_t(rng.below(uint64_t(i) + 1))]);
  order->clear();
  order->reserve(size_t(first));
  for (size_t w = 0; w < blocks.size(); w += size_t(window_blocks)) {
    const size_t begin = order->size();
    for (size_t b = w; b < std::min(blocks.size(), w + size_t(window_blocks)); ++b)
      for (int64_t k = 0; k < blocks[b].second; ++k) order->push_back(blocks[b].first + k);
    for (size_t i = order->size() - 1; i > begin; --i)
      std::swap((*order)[i], (*order)[begin + rng.below(uint64_t(i - begin) + 1)]);
  }
}

int64_t steps_per_epoch(int64_t n, int64_t batch_size, bool drop_last) {
  TT_CHECK(n >= 0 && batch_size >= 1, "n ", n, ", batch size ", batch_size);
  return drop_last ? n / batch_size : (n + batch_size - 1) / batch_size;
}

RankSlice rank_slice(int64_t size, int rank, int ranks) {
  TT_CHECK(ranks >= 1 && rank >= 0 && rank < ranks && size >= 0, "rank ", rank, " of ", ranks,
           ", size ", size);
  const int64_t base = size / ranks, extra = size % ranks;
  RankSlice s;
  s.offset = rank * base + std::min<int64_t>(rank, extra);
  s.count = base + (rank < extra ? 1 : 0);
  return s;
}

}  // namespace transteleop
