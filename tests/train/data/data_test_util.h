// Tiny datasets for the loader tests, written directly with ShardWriter (no rendering): shard k's
// sample i is tests/dataset/test_pairs.h test_pair(1000 k + i), so contents are known and varied.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "dataset/shard_writer.h"
#include "tests/dataset/test_pairs.h"

namespace transteleop::testing {

struct TestShardSpec {
  std::string split;  // "train", "val", "test"
  int64_t count = 0;
};

inline uint64_t test_sample_seed(int64_t shard, int64_t i) { return uint64_t(shard * 1000 + i); }

// Writes <dir>/<split>/shard-0000k.h5 for each spec k, all with `config` as generator config.
inline void write_test_dataset(const std::string& dir, const std::vector<TestShardSpec>& specs,
                               const std::string& config = "seed: 1\n# loader test\n") {
  for (size_t k = 0; k < specs.size(); ++k) {
    const std::filesystem::path folder = std::filesystem::path(dir) / specs[k].split;
    std::filesystem::create_directories(folder);
    char name[32];
    std::snprintf(name, sizeof(name), "shard-%05zu.h5", k);
    ShardInfo info;
    info.generator_config = config;
    info.source_revision = "test";
    info.shard_index = int64_t(k);
    info.num_shards = int64_t(specs.size());
    info.split = specs[k].split;
    info.origin = "synthetic";
    info.capacity = specs[k].count;
    ShardWriter writer((folder / name).string(), info, ShardWriteOptions{.deflate_level = 1});
    for (int64_t i = 0; i < specs[k].count; ++i) {
      Pair p = test_pair(test_sample_seed(int64_t(k), i));
      p.origin = PairOrigin::kSynthetic;
      p.frame_name.clear();
      writer.append(p);
    }
    writer.finish({});
  }
}

// A fresh, empty directory for the running test (fresh_test_dir: removed when the test program
// exits).
inline std::string fresh_data_test_dir(const std::string& name) { return fresh_test_dir(name); }

// Flips `n` bytes in the middle of the file (XOR 0xFF).
inline void flip_middle_bytes(const std::string& path, int n = 64) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(0, std::ios::end);
  const std::streamoff size = f.tellg();
  std::vector<char> bytes(static_cast<size_t>(n));
  f.seekg(size / 2);
  f.read(bytes.data(), n);
  for (char& b : bytes) b = char(~b);
  f.seekp(size / 2);
  f.write(bytes.data(), n);
}

}  // namespace transteleop::testing
