// Run options for the sharded-run tests: the given shards on the given threads, no progress log.
#pragma once

#include "dataset/shard_runner.h"

namespace transteleop::testing {

inline RunOptions quiet(ShardRange range, int threads) {
  RunOptions options;
  options.shards = range;
  options.threads = threads;
  options.log = nullptr;
  return options;
}

}  // namespace transteleop::testing
