#include "dataset/shard_reader.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <vector>

#include "core/error.h"
#include "dataset/hdf5_util.h"

namespace transteleop {

namespace {

constexpr int kBlockSamples = 64;

// Opens `path` read-only; on failure returns an invalid handle and says why.
H5Id open_file(const std::string& path, std::string* why) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    *why = "no such file";
    return {};
  }
  H5Quiet quiet;
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) {
    *why = str("not a readable HDF5 file (truncated or damaged?): ", hdf5_error_text());
    return {};
  }
  return H5Id(file, H5Fclose);
}

bool read_info(hid_t file, ShardInfo* info, std::string* why) {
  std::string format;
  if (!read_string_attribute(file, "format", &format) || format != kShardFormatName) {
    *why = str("not a transteleop shard (root attribute 'format' should be '", kShardFormatName,
               "', found ", format.empty() ? std::string("none") : "'" + format + "'", ")");
    return false;
  }
  int64_t version = 0, complete = 0;
  bool ok = read_int_attribute(file, "schema_version", &version);
  info->schema_version = static_cast<int>(version);
  ok = ok && read_string_attribute(file, "generator_config", &info->generator_config);
  ok = ok && read_string_attribute(file, "source_revision", &info->source_revision);
  ok = ok && read_int_attribute(file, "shard_index", &info->shard_index);
  ok = ok && read_int_attribute(file, "num_shards", &info->num_shards);
  ok = ok && read_string_attribute(file, "split", &info->split);
  ok = ok && read_string_attribute(file, "origin", &info->origin);
  ok = ok && read_int_attribute(file, "capacity", &info->capacity);
  ok = ok && read_int_attribute(file, "count", &info->count);
  ok = ok && read_int_attribute(file, "rejected_retarget", &info->rejected.retarget);
  ok = ok && read_int_attribute(file, "rejected_human_crop", &info->rejected.human_crop);
  ok = ok && read_int_attribute(file, "rejected_robot_crop", &info->rejected.robot_crop);
  ok = ok && read_int_attribute(file, "complete", &complete);
  if (!ok) {
    *why = "root attributes missing or of the wrong type (an unfinished or foreign file?)";
    return false;
  }
  info->complete = complete == 1;
  return true;
}

}  // namespace

std::optional<ShardInfo> read_shard_info(const std::string& path, std::string* why) {
  std::string reason;
  std::optional<ShardInfo> result;
  H5Id file = open_file(path, &reason);
  if (file.valid()) {
    ShardInfo info;
    if (read_info(file.get(), &info, &reason)) result = info;
  }
  if (!result && why != nullptr) *why = reason;
  return result;
}

struct ShardReader::Impl {
  std::string path;
  ShardInfo info;
  H5Id file;
  std::vector<H5Id> datasets;  // shard_fields() order, then crc32
  std::vector<std::vector<uint8_t>> block;  // per dataset: the rows of the cached block
  int64_t block_begin = -1, block_size = 0;

  std::string where() const { return str("shard '", path, "'"); }

  size_t row_bytes(size_t d) const {
    const auto fields = shard_fields();
    return d < fields.size() ? fields[d].bytes() : sizeof(uint32_t);
  }

  void open_dataset(const char* name, ShardElementType type, const std::vector<int>& shape) {
    H5Quiet quiet;
    const hid_t id = H5Dopen2(file.get(), name, H5P_DEFAULT);
    if (id < 0) throw Error(str(where(), ": dataset '", name, "' is missing (", hdf5_error_text(), ")"));
    H5Id dataset(id, H5Dclose);
    H5Id file_type(H5Dget_type(id), H5Tclose);
    H5Id expected = h5_file_type(type);
    if (H5Tequal(file_type.get(), expected.get()) <= 0)
      throw Error(str(where(), ": dataset '", name, "' is not of type ",
                      shard_element_type_name(type), " (little-endian)"));
    H5Id space(H5Dget_space(id), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    std::vector<hsize_t> dims(std::max(rank, 0));
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    std::vector<hsize_t> want = {hsize_t(info.count)};
    for (int d : shape) want.push_back(hsize_t(d));
    if (dims != want) {
      auto show = [](const std::vector<hsize_t>& v) {
        std::string s = "(";
        for (size_t i = 0; i < v.size(); ++i) s += str(i ? ", " : "", v[i]);
        return s + ")";
      };
      throw Error(str(where(), ": dataset '", name, "' has shape ", show(dims), ", expected ",
                      show(want), " (count = ", info.count, ")"));
    }
    datasets.push_back(std::move(dataset));
  }

  // Reads rows [begin, begin + n) of every dataset into `out`. Returns "" or what failed.
  std::string read_rows(int64_t begin, int64_t n, std::vector<std::vector<uint8_t>>* out) {
    H5Quiet quiet;
    const auto fields = shard_fields();
    out->resize(datasets.size());
    for (size_t d = 0; d < datasets.size(); ++d) {
      const bool is_crc = d == fields.size();
      const ShardElementType type = is_crc ? ShardElementType::kUint32 : fields[d].type;
      std::vector<hsize_t> start = {hsize_t(begin)}, count = {hsize_t(n)};
      if (!is_crc) {
        for (int s : fields[d].sample_shape) {
          start.push_back(0);
          count.push_back(hsize_t(s));
        }
      }
      (*out)[d].resize(row_bytes(d) * size_t(n));
      H5Id file_space(H5Dget_space(datasets[d].get()), H5Sclose);
      H5Id memory_space(H5Screate_simple(int(count.size()), count.data(), nullptr), H5Sclose);
      H5Id memory_type = h5_memory_type(type);
      if (H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr,
                              count.data(), nullptr) < 0 ||
          H5Dread(datasets[d].get(), memory_type.get(), memory_space.get(), file_space.get(),
                  H5P_DEFAULT, (*out)[d].data()) < 0) {
        return str("dataset '", is_crc ? kShardChecksumField : fields[d].name,
                   "' cannot be read: ", hdf5_error_text());
      }
    }
    return "";
  }
};

ShardReader::ShardReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.path = path;
  std::string why;
  m.file = open_file(path, &why);
  if (!m.file.valid()) throw Error(str(m.where(), ": ", why));
  if (!read_info(m.file.get(), &m.info, &why)) throw Error(str(m.where(), ": ", why));
  if (m.info.schema_version != kShardSchemaVersion)
    throw Error(str(m.where(), ": schema version ", m.info.schema_version, ", this build reads ",
                    kShardSchemaVersion, " (regenerate it, or read it with a matching build)"));
  if (!m.info.complete)
    throw Error(str(m.where(), ": not marked complete (an interrupted generator?); rerun "
                    "'transteleop dataset generate' to redo it"));
  if (m.info.count < 0) throw Error(str(m.where(), ": negative count ", m.info.count));
  for (const ShardField& f : shard_fields()) m.open_dataset(f.name, f.type, f.sample_shape);
  m.open_dataset(kShardChecksumField, ShardElementType::kUint32, {});
}

ShardReader::~ShardReader() = default;
ShardReader::ShardReader(ShardReader&&) noexcept = default;
ShardReader& ShardReader::operator=(ShardReader&&) noexcept = default;

const std::string& ShardReader::path() const { return impl_->path; }
const ShardInfo& ShardReader::info() const { return impl_->info; }
int64_t ShardReader::size() const { return impl_->info.count; }

void ShardReader::read(int64_t index, Pair* pair) {
  Impl& m = *impl_;
  TT_CHECK(index >= 0 && index < m.info.count, "sample ", index, " out of range [0, ",
           m.info.count, ")");
  const std::vector<std::vector<uint8_t>>* rows = &m.block;
  int64_t row = index - m.block_begin;
  std::vector<std::vector<uint8_t>> single;
  if (m.block_begin < 0 || row < 0 || row >= m.block_size) {
    const int64_t begin = index - index % kBlockSamples;
    const int64_t n = std::min<int64_t>(kBlockSamples, m.info.count - begin);
    m.block_begin = -1;
    if (m.read_rows(begin, n, &m.block).empty()) {
      m.block_begin = begin;
      m.block_size = n;
      row = index - begin;
    } else {
      // A damaged chunk somewhere in the block: read only this sample, so that the error (if
      // any) is about it and the undamaged samples of the block stay readable.
      const std::string error = m.read_rows(index, 1, &single);
      if (!error.empty())
        throw Error(str(m.where(), ": sample ", index, ": ", error,
                        " (the file is damaged: regenerate this shard)"));
      rows = &single;
      row = 0;
    }
  }
  const auto fields = shard_fields();
  uint32_t crc = 0;
  for (size_t f = 0; f < fields.size(); ++f) {
    const uint8_t* bytes = (*rows)[f].data() + size_t(row) * fields[f].bytes();
    crc = crc32_update(crc, bytes, fields[f].bytes());
  }
  uint32_t stored = 0;
  std::memcpy(&stored, (*rows)[fields.size()].data() + size_t(row) * sizeof(uint32_t),
              sizeof(stored));
  if (crc != stored)
    throw Error(str(m.where(), ": sample ", index, ": CRC-32 mismatch (stored 0x", std::hex,
                    stored, ", computed 0x", crc, std::dec,
                    "): the sample's data is damaged (regenerate this shard)"));
  for (size_t f = 0; f < fields.size(); ++f)
    fields[f].unpack((*rows)[f].data() + size_t(row) * fields[f].bytes(), pair);
}

Pair ShardReader::read(int64_t index) {
  Pair pair;
  read(index, &pair);
  return pair;
}

}  // namespace transteleop
