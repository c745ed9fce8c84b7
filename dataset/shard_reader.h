// Reads shards (shard_format.h) back, checking every sample: HDF5 verifies the Fletcher32
// checksum of every chunk it reads, and the reader recomputes each sample's CRC-32 and compares
// it with the stored one. Any mismatch, a truncated or unreadable file, a missing field or a
// field of the wrong shape throws Error naming the shard file and, where one is involved, the
// sample index.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "dataset/sample.h"
#include "dataset/shard_format.h"

namespace transteleop {

// Only the root attributes, cheaply (no sample data is read). nullopt when the file is missing,
// is not a readable HDF5 file, or lacks the attributes; `why` (if given) then says which.
// A shard whose attributes say complete = 1 may still hold corrupt samples: ShardReader checks.
std::optional<ShardInfo> read_shard_info(const std::string& path, std::string* why = nullptr);

class ShardReader {
 public:
  // Opens a complete shard. Throws Error naming the file when it cannot be opened (missing,
  // truncated, not HDF5), is not a transteleop shard, has another schema version, is not marked
  // complete, or a dataset is missing or has the wrong type or shape.
  explicit ShardReader(const std::string& path);
  ~ShardReader();
  ShardReader(ShardReader&&) noexcept;
  ShardReader& operator=(ShardReader&&) noexcept;

  const std::string& path() const;
  const ShardInfo& info() const;
  int64_t size() const;  // samples, = info().count

  // Sample `index` in [0, size()) (TT_CHECKed), verified. Reads go by blocks of 64 samples, so
  // reading in order touches each chunk once. Throws Error "shard '<path>': sample <index>: ..."
  // for a damaged chunk (Fletcher32 or decompression failure) or a CRC-32 mismatch.
  void read(int64_t index, Pair* pair);
  Pair read(int64_t index);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace transteleop
