// The shard schema: what a shard file holds, field by field, in one table that the writer, the
// reader, the per-sample checksum and docs/dataset.md all follow.
//
// A shard is one HDF5 file (docs/dataset.md has the h5py view):
//   /<field>     one dataset per field of the table below, first dimension = the sample index,
//                chunked, shuffle + deflate compressed, Fletcher32 checksummed per chunk;
//   /crc32       (N) uint32: CRC-32 (IEEE, as zlib's crc32) of the sample's packed bytes, i.e. of
//                the little-endian bytes of every field of that sample in table order;
//   root attributes: see ShardInfo.
// Element types are little-endian IEEE floats / unsigned integers, in the file as in memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/crc32.h"
#include "dataset/sample.h"

namespace transteleop {

// Bumped whenever a field, a type, a shape or an attribute changes meaning.
inline constexpr int kShardSchemaVersion = 1;
// The root attribute "format" of every shard.
inline constexpr const char* kShardFormatName = "transteleop.pairs";

enum class ShardElementType { kFloat32, kFloat64, kUint8, kUint32, kUint64, kFixedString };
size_t shard_element_bytes(ShardElementType type);  // kFixedString: kPairFrameNameBytes
const char* shard_element_type_name(ShardElementType type);  // "float32", ..., "S64"

struct ShardField {
  const char* name;               // HDF5 dataset name, e.g. "joints_rad"
  ShardElementType type;
  std::vector<int> sample_shape;  // shape of one sample's entry; {} for a scalar
  int chunk_samples;              // samples per HDF5 chunk
  const char* description;        // units and frame; stored as the dataset's "description"
  // Packs this field of `pair` into bytes() bytes at `out` (row-major, little-endian), and back.
  void (*pack)(const Pair& pair, uint8_t* out);
  void (*unpack)(const uint8_t* in, Pair* pair);

  size_t elements() const;  // product of sample_shape
  size_t bytes() const;     // per sample
};

// Every stored field of a Pair, in the canonical order (the checksum's byte order).
std::span<const ShardField> shard_fields();
inline constexpr const char* kShardChecksumField = "crc32";

// The packed bytes of a whole sample (all fields in table order) and their CRC-32.
size_t packed_sample_bytes();
void pack_sample(const Pair& pair, std::vector<uint8_t>* bytes);
uint32_t sample_checksum(const Pair& pair);

// Pairs that were drawn and thrown away, by reason; stored as the shard's rejected_* attributes.
struct RejectCounts {
  int64_t retarget = 0;     // fingertip error above the config's threshold
  int64_t human_crop = 0;   // no usable hand in the human frame (out of view, too near, too far)
  int64_t robot_crop = 0;   // the robot hand not fully usable in the frontal frame
  int64_t total() const { return retarget + human_crop + robot_crop; }
  RejectCounts& operator+=(const RejectCounts& other);
};

// The root attributes of a shard.
struct ShardInfo {
  int schema_version = kShardSchemaVersion;
  std::string generator_config;  // the YAML text of the config the shard was made with
  std::string source_revision;   // `git describe` of the build that wrote it, or "unknown"
  int64_t shard_index = 0;
  int64_t num_shards = 0;        // shards in the whole dataset of that config
  std::string split;             // "train", "val" or "test"
  std::string origin;            // pair_origin_name(): "synthetic" or "recording"
  int64_t capacity = 0;          // slots planned (samples_per_shard; frames for a recording)
  int64_t count = 0;             // samples stored (= the first dimension of every dataset)
  RejectCounts rejected;
  bool complete = false;         // written last, just before the file is renamed into place
};

// The revision this build was made from (the TT_SOURCE_REVISION compile definition, else
// "unknown").
const char* build_source_revision();

// Names stored as root attributes so that a shard explains itself (h5py: f.attrs['joint_names']).
std::vector<std::string> pair_joint_names();           // (22) "FFJ4", ... "THJ1"
std::vector<std::string> pair_robot_keypoint_names();  // (15) "THtip", "THmiddle", ...
std::vector<std::string> pair_human_keypoint_names();  // (21) BigHand order
std::vector<std::string> pair_hand_angle_names();      // (20) hand_dof_name order

}  // namespace transteleop
