// Runs a sharded job: worker threads make the pairs of every slot of the requested shards, one
// writer (the calling thread) appends them to the shards in slot order. What a pair is comes
// from a PairMaker (the synthetic pipeline, generator.h; a recording, bighand_import.h); this
// file knows only slots, order, files and resumption.
//
// Determinism: slot (k, i) of shard k must be a pure function of the job and (k, i); the maker
// says so. Then the order of appends is fixed and the shard file's bytes do not depend on the
// thread count or on which thread made which pair.
//
// Layout: <out_dir>/<split>/shard-<k, 5 digits>.h5. Resumption: a shard whose file exists,
// reads as complete with the same generator config, shard index and capacity is skipped (only
// its attributes are read); anything else at that name, and any partial file, is redone.
#pragma once

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/progress.h"
#include "dataset/sample.h"
#include "dataset/shard_format.h"
#include "dataset/shard_writer.h"

namespace transteleop {

// Wall time per pipeline stage, summed over pairs (and over threads when merged), seconds.
struct StageTimes {
  std::vector<std::pair<std::string, double>> seconds;  // in pipeline order
  void add(const std::string& stage, double s);
  StageTimes& operator+=(const StageTimes& other);
  double total() const;
};

// What a slot produced: a pair (accepted) or nothing (the slot is dropped, e.g. a recording's
// frame whose retargeting is rejected), plus the candidates thrown away on the way.
struct SlotOutcome {
  bool accepted = false;
  RejectCounts rejected;
};

// One per worker thread, created in that thread (an OSMesa context belongs to its thread).
class PairMaker {
 public:
  virtual ~PairMaker() = default;
  // Fills *pair (allocated by make_empty_pair()) for slot `index` of shard `shard`. Must depend
  // only on the job and (shard, index). Throws Error for bad input (stops the whole run).
  virtual SlotOutcome make(int64_t shard, int64_t index, Pair* pair) = 0;
  // Time per stage so far (for the bench and the run report).
  virtual StageTimes stage_times() const { return {}; }
};
using PairMakerFactory = std::function<std::unique_ptr<PairMaker>()>;

// The job's shards: how many, each one's split and number of slots, and what goes into the
// attributes.
struct ShardPlan {
  int64_t num_shards = 0;
  std::function<std::string(int64_t)> split;     // "train" / "val" / "test" of shard k
  std::function<int64_t(int64_t)> capacity;      // slots of shard k
  std::string origin;                            // pair_origin_name()
  std::string generator_config;                  // YAML text, stored in every shard
  // A complete shard whose stored config is this one also counts as made by this plan: the
  // form shards had before the input files were recorded (dataset_config.h input_files_record),
  // so reruns over older output still skip its finished shards. Empty: none.
  std::string legacy_generator_config;
  std::string source_revision = build_source_revision();
  ShardWriteOptions write;
};

// <out_dir>/<split>/shard-00042.h5
std::string shard_file_path(const std::string& out_dir, const std::string& split, int64_t shard);

struct ShardRange {
  int64_t begin = 0, end = 0;  // [begin, end)
};
// "A:B" (either side may be empty: ":B" = "0:B", "A:" = "A:num_shards") or "K" (= "K:K+1").
// Throws Error naming the text when it is malformed or outside [0, num_shards].
ShardRange parse_shard_range(const std::string& text, int64_t num_shards);

struct RunOptions {
  ShardRange shards;
  int threads = 1;     // worker threads (the calling thread writes)
  ProgressStyle progress = ProgressStyle::kAuto;
  FILE* log = stderr;  // progress and per-shard notes; nullptr: silent
  std::string label = "generate";  // the progress bar's label
};

struct RunReport {
  int64_t shards_written = 0, shards_skipped = 0;
  int64_t pairs_written = 0;
  RejectCounts rejected;
  double seconds = 0.0;        // wall time of the run
  double write_seconds = 0.0;  // the writer thread's time in ShardWriter (compression, I/O)
  StageTimes stages;           // summed over the worker threads
};

// Makes the shards plan.shards in `options.shards` under out_dir (created if missing). Throws
// Error when a complete shard there was made with another generator config (use another
// out_dir or delete it), when the maker throws (the first error is rethrown once the other
// threads have stopped; no partial shard is left at a final name), or on write failures.
RunReport run_shards(const ShardPlan& plan, const PairMakerFactory& make_maker,
                     const std::string& out_dir, const RunOptions& options);

}  // namespace transteleop
