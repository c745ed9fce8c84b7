#include "dataset/shard_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "core/error.h"
#include "dataset/hdf5_util.h"

namespace transteleop {

namespace {

// Samples per H5Dwrite: the chunk size of the small fields, so their chunks are written whole
// (each chunk compressed once, and the bytes do not depend on chunk-cache evictions).
constexpr int kBatchSamples = 64;

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_DIRECTORY : 0) | O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(str("cannot open '", path, "' to fsync it: ", std::strerror(errno)));
  const int status = ::fsync(fd);
  const int saved_errno = errno;
  ::close(fd);
  if (status != 0) throw Error(str("fsync of '", path, "' failed: ", std::strerror(saved_errno)));
}

}  // namespace

std::string partial_shard_path(const std::string& path) { return path + ".partial"; }

struct ShardWriter::Impl {
  std::string path, partial_path;
  ShardInfo info;
  ShardWriteOptions options;
  H5Id file;
  std::vector<H5Id> datasets;      // one per shard_fields() entry, then crc32
  std::vector<std::vector<uint8_t>> staging;  // per dataset: up to kBatchSamples samples' bytes
  std::vector<uint32_t> staged_crc;
  int staged = 0;
  int64_t written = 0;
  bool finished = false;

  std::string where() const { return str("shard '", path, "'"); }

  H5Id create_dataset(const char* name, ShardElementType type, const std::vector<int>& shape,
                      int chunk_samples, const char* description) {
    std::vector<hsize_t> dims = {0}, max_dims = {H5S_UNLIMITED}, chunk = {hsize_t(chunk_samples)};
    for (int d : shape) {
      dims.push_back(d);
      max_dims.push_back(d);
      chunk.push_back(d);
    }
    H5Id space(H5Screate_simple(int(dims.size()), dims.data(), max_dims.data()), H5Sclose);
    H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    h5_check(H5Pset_chunk(dcpl.get(), int(chunk.size()), chunk.data()), where() + ": chunk layout");
    // Filter order on write: shuffle (bytes of equal significance together), deflate, then
    // Fletcher32 over the compressed chunk (verified by HDF5 on every read).
    h5_check(H5Pset_shuffle(dcpl.get()), where() + ": shuffle filter");
    if (options.deflate_level > 0)
      h5_check(H5Pset_deflate(dcpl.get(), unsigned(options.deflate_level)), where() + ": deflate");
    h5_check(H5Pset_fletcher32(dcpl.get()), where() + ": Fletcher32 filter");
    h5_check(H5Pset_obj_track_times(dcpl.get(), false), where() + ": time tracking");
    H5Id file_type = h5_file_type(type);
    H5Id dataset(h5_check(H5Dcreate2(file.get(), name, file_type.get(), space.get(), H5P_DEFAULT,
                                     dcpl.get(), H5P_DEFAULT),
                          str(where(), ": create dataset '", name, "'")),
                 H5Dclose);
    write_string_attribute(dataset.get(), "description", description);
    return dataset;
  }

  void flush_batch() {
    if (staged == 0) return;
    const auto fields = shard_fields();
    for (size_t f = 0; f <= fields.size(); ++f) {
      const bool is_crc = f == fields.size();
      const ShardElementType type = is_crc ? ShardElementType::kUint32 : fields[f].type;
      const std::vector<int> shape = is_crc ? std::vector<int>{} : fields[f].sample_shape;
      const char* name = is_crc ? kShardChecksumField : fields[f].name;
      const void* data = is_crc ? static_cast<const void*>(staged_crc.data()) : staging[f].data();

      std::vector<hsize_t> new_dims = {hsize_t(written + staged)}, start = {hsize_t(written)},
                           count = {hsize_t(staged)};
      for (int d : shape) {
        new_dims.push_back(d);
        start.push_back(0);
        count.push_back(d);
      }
      const hid_t dataset = datasets[f].get();
      const std::string what = str(where(), ": write '", name, "' samples ", written, "..",
                                   written + staged - 1);
      h5_check(H5Dset_extent(dataset, new_dims.data()), what);
      H5Id file_space(h5_check(H5Dget_space(dataset), what), H5Sclose);
      h5_check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                                   count.data(), nullptr),
               what);
      H5Id memory_space(H5Screate_simple(int(count.size()), count.data(), nullptr), H5Sclose);
      H5Id memory_type = h5_memory_type(type);
      h5_check(H5Dwrite(dataset, memory_type.get(), memory_space.get(), file_space.get(),
                        H5P_DEFAULT, data),
               what);
    }
    written += staged;
    staged = 0;
  }

  void write_root_attributes() {
    const hid_t root = file.get();
    write_string_attribute(root, "format", kShardFormatName);
    write_int_attribute(root, "schema_version", info.schema_version);
    write_string_attribute(root, "generator_config", info.generator_config);
    write_string_attribute(root, "source_revision", info.source_revision);
    write_int_attribute(root, "shard_index", info.shard_index);
    write_int_attribute(root, "num_shards", info.num_shards);
    write_string_attribute(root, "split", info.split);
    write_string_attribute(root, "origin", info.origin);
    write_int_attribute(root, "capacity", info.capacity);
    write_int_attribute(root, "count", info.count);
    write_int_attribute(root, "rejected_retarget", info.rejected.retarget);
    write_int_attribute(root, "rejected_human_crop", info.rejected.human_crop);
    write_int_attribute(root, "rejected_robot_crop", info.rejected.robot_crop);
    write_int_attribute(root, "crop_size_px", kPairCropSizePx);
    write_string_list_attribute(root, "joint_names", pair_joint_names());
    write_string_list_attribute(root, "robot_keypoint_names", pair_robot_keypoint_names());
    write_string_list_attribute(root, "human_keypoint_names", pair_human_keypoint_names());
    write_string_list_attribute(root, "hand_angle_names", pair_hand_angle_names());
    write_int_attribute(root, "complete", 1);  // last: a file with it set has everything above
  }

  void discard() {
    datasets.clear();
    file.reset();
    std::remove(partial_path.c_str());
  }
};

ShardWriter::ShardWriter(const std::string& path, const ShardInfo& info,
                         const ShardWriteOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  m.partial_path = partial_shard_path(path);
  m.info = info;
  m.options = options;
  if (options.deflate_level < 0 || options.deflate_level > 9)
    throw Error(str(m.where(), ": deflate level ", options.deflate_level, " is not in 0..9"));

  H5Quiet quiet;
  H5Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  h5_check(H5Pset_obj_track_times(fcpl.get(), false), m.where() + ": time tracking");
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  h5_check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), m.where() + ": close degree");
  const hid_t file = H5Fcreate(m.partial_path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get());
  if (file < 0) {
    const std::string parent = std::filesystem::path(m.partial_path).parent_path().string();
    throw Error(str("cannot create shard file '", m.partial_path, "': ", hdf5_error_text(),
                    std::filesystem::is_directory(parent.empty() ? "." : parent)
                        ? " (is the disk full or the directory read-only?)"
                        : str(" (the directory '", parent, "' does not exist)")));
  }
  m.file = H5Id(file, H5Fclose);
  try {
    for (const ShardField& f : shard_fields()) {
      m.datasets.push_back(
          m.create_dataset(f.name, f.type, f.sample_shape, f.chunk_samples, f.description));
      m.staging.emplace_back(f.bytes() * kBatchSamples);
    }
    m.datasets.push_back(m.create_dataset(kShardChecksumField, ShardElementType::kUint32, {},
                                          kBatchSamples,
                                          "CRC-32 of the sample's packed fields (docs/dataset.md)"));
    m.staged_crc.resize(kBatchSamples);
  } catch (...) {
    m.discard();
    throw;
  }
}

ShardWriter::~ShardWriter() {
  if (impl_ && !impl_->finished) impl_->discard();
}

void ShardWriter::append(const Pair& pair) {
  Impl& m = *impl_;
  TT_CHECK(!m.finished, "append() after finish()");
  check_pair_shape(pair);
  const auto fields = shard_fields();
  uint32_t crc = 0;
  for (size_t f = 0; f < fields.size(); ++f) {
    uint8_t* out = m.staging[f].data() + size_t(m.staged) * fields[f].bytes();
    fields[f].pack(pair, out);
    crc = crc32_update(crc, out, fields[f].bytes());
  }
  m.staged_crc[m.staged] = crc;
  ++m.staged;
  if (m.staged == kBatchSamples) {
    H5Quiet quiet;
    m.flush_batch();
  }
}

int64_t ShardWriter::count() const { return impl_->written + impl_->staged; }

const std::string& ShardWriter::path() const { return impl_->path; }

void ShardWriter::finish(const RejectCounts& rejected) {
  Impl& m = *impl_;
  TT_CHECK(!m.finished, "finish() called twice");
  try {
    H5Quiet quiet;
    m.flush_batch();
    m.info.count = m.written;
    m.info.rejected = rejected;
    m.info.complete = true;
    m.write_root_attributes();
    m.datasets.clear();
    if (m.file.close_checked() < 0)
      throw Error(str("closing shard file '", m.partial_path, "' failed: ", hdf5_error_text()));
    fsync_path(m.partial_path, false);
    if (std::rename(m.partial_path.c_str(), m.path.c_str()) != 0)
      throw Error(str("cannot rename '", m.partial_path, "' to '", m.path, "': ",
                      std::strerror(errno)));
    m.finished = true;
    const std::string parent = std::filesystem::path(m.path).parent_path().string();
    fsync_path(parent.empty() ? "." : parent, true);
  } catch (...) {
    if (!m.finished) m.discard();
    throw;
  }
}

}  // namespace transteleop
