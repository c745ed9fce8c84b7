// Writes one shard (shard_format.h) so that a file at the shard's name is always complete:
// samples go to "<path>.partial"; finish() writes the attributes (complete = 1 last), closes the
// file, fsyncs it, renames it to <path> and fsyncs the directory. A writer destroyed before
// finish() (an exception, a stop) deletes its partial file; a killed process leaves only the
// partial file, which a rerun overwrites.
//
// Bytes are a pure function of the calls: no timestamps are stored (object time tracking off),
// samples are written in append order in whole batches, attributes in a fixed order. So the same
// samples and info give the same file on every run and machine (with the same HDF5 and zlib).
//
// One thread at a time per writer (HDF5's thread-safe build serializes calls anyway).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "dataset/sample.h"
#include "dataset/shard_format.h"

namespace transteleop {

struct ShardWriteOptions {
  // zlib level of the deflate filter, 0..9 (0: no deflate; shuffle and Fletcher32 stay on).
  int deflate_level = 1;
};

// Where a shard's data lives until it is complete.
std::string partial_shard_path(const std::string& path);

class ShardWriter {
 public:
  // Creates (truncating) partial_shard_path(path) and the datasets. `info` gives the attributes
  // written by finish() (its count, rejected and complete fields are filled in there). Throws
  // Error naming the file when it cannot be created (missing directory, permissions, disk).
  ShardWriter(const std::string& path, const ShardInfo& info, const ShardWriteOptions& options = {});
  ~ShardWriter();
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;

  // Adds the next sample (shapes TT_CHECKed: check_pair_shape). Throws Error on a write failure.
  void append(const Pair& pair);
  int64_t count() const;

  // Flushes the last batch, records `rejected`, count and complete = 1, and publishes the file at
  // `path` (atomically replacing any file there). Throws Error naming the file on failure (the
  // partial file is then removed).
  void finish(const RejectCounts& rejected);

  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace transteleop
