#include "train/data/pair_dataset.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "core/error.h"
#include "dataset/hdf5_util.h"
#include "dataset/shard_reader.h"

namespace transteleop {

namespace {

namespace fs = std::filesystem;

// FNV-1a, 64 bit.
struct Fnv1a {
  uint64_t h = 0xCBF29CE484222325ull;
  void add(const void* data, size_t n) {
    const auto* p = static_cast<const uint8_t*>(data);
    for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 0x100000001B3ull;
  }
  void add(const std::string& s) {
    add_int(int64_t(s.size()));
    add(s.data(), s.size());
  }
  void add_int(int64_t v) {
    uint8_t b[8];
    for (int i = 0; i < 8; ++i) b[i] = uint8_t(uint64_t(v) >> (8 * i));  // little-endian
    add(b, 8);
  }
};

// The stored per-sample CRC-32s of a shard (the "crc32" dataset), without reading the samples.
std::vector<uint32_t> read_stored_crcs(const std::string& path, int64_t count) {
  H5Quiet quiet;
  const hid_t file_id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_id < 0) throw Error(str("shard '", path, "': cannot be opened: ", hdf5_error_text()));
  H5Id file(file_id, H5Fclose);
  const hid_t dataset_id = H5Dopen2(file.get(), kShardChecksumField, H5P_DEFAULT);
  if (dataset_id < 0)
    throw Error(str("shard '", path, "': dataset '", kShardChecksumField, "' is missing"));
  H5Id dataset(dataset_id, H5Dclose);
  H5Id space(H5Dget_space(dataset.get()), H5Sclose);
  hsize_t dims[1] = {0};
  if (H5Sget_simple_extent_ndims(space.get()) != 1 ||
      H5Sget_simple_extent_dims(space.get(), dims, nullptr) != 1 || int64_t(dims[0]) != count)
    throw Error(str("shard '", path, "': dataset '", kShardChecksumField, "' should have shape (",
                    count, ") (the count attribute)"));
  std::vector<uint32_t> crcs(size_t(count), 0);
  if (count > 0 && H5Dread(dataset.get(), H5T_NATIVE_UINT32, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                           crcs.data()) < 0)
    throw Error(str("shard '", path, "': dataset '", kShardChecksumField,
                    "' cannot be read (the file is damaged: regenerate this shard): ",
                    hdf5_error_text()));
  return crcs;
}

// Training fields of `n` samples, packed (RAM mode: the whole split; streaming: one block).
struct SampleStore {
  std::vector<float> human, robot, joints;  // (n, 96 * 96), (n, 96 * 96), (n, 22)
  std::vector<std::array<Eigen::Vector2f, kPairNumRobotKeypoints>> keypoints;  // (n)

  void resize(int64_t n) {
    human.resize(size_t(n) * kCropPixels);
    robot.resize(size_t(n) * kCropPixels);
    joints.resize(size_t(n) * kPairNumJoints);
    keypoints.resize(size_t(n));
  }
  void put(int64_t slot, const Pair& pair) {
    const size_t g = size_t(slot);
    std::memcpy(&human[g * kCropPixels], pair.human_crop.ptr<float>(0), kCropPixels * sizeof(float));
    std::memcpy(&robot[g * kCropPixels], pair.robot_crop.ptr<float>(0), kCropPixels * sizeof(float));
    std::copy(pair.joints_rad.begin(), pair.joints_rad.end(), &joints[g * kPairNumJoints]);
    keypoints[g] = pair.robot_keypoints_px;
  }
  SampleView view(int64_t slot) const {
    const size_t g = size_t(slot);
    SampleView v;
    v.human = &human[g * kCropPixels];
    v.robot = &robot[g * kCropPixels];
    v.joints_rad = &joints[g * kPairNumJoints];
    v.robot_keypoints_px = &keypoints[g];
    return v;
  }
};

void ensure_crop(cv::Mat1f* crop) {
  if (crop->rows != kPairCropSizePx || crop->cols != kPairCropSizePx || !crop->isContinuous() ||
      crop->u == nullptr || crop->u->refcount > 1)
    *crop = cv::Mat1f(kPairCropSizePx, kPairCropSizePx);
}

}  // namespace

struct PairDataset::Impl {
  std::string directory;
  std::string split;
  std::string generator_config;
  std::string fingerprint;
  std::vector<DatasetShard> shards;
  int64_t size = 0;
  bool in_ram = false;

  SampleStore ram;  // RAM mode: every sample

  // Streaming mode: LRU caches of decoded blocks and of open shard files, under one lock.
  struct CachedBlock {
    int64_t block = -1;  // global block number, -1: empty
    uint64_t last_used = 0;
    SampleStore samples;
  };
  struct OpenShard {
    int64_t shard = -1;  // position in `shards`, -1: none
    uint64_t last_used = 0;
    std::optional<ShardReader> reader;
  };
  std::mutex stream_mutex;
  std::vector<CachedBlock> blocks;
  std::vector<OpenShard> open_shards;
  Pair stream_pair = make_empty_pair();
  uint64_t tick = 0;
  int64_t blocks_read = 0;

  void find_shards(const PairDatasetOptions& options);
  void load_into_ram();
  ShardReader& reader_for(size_t shard);                        // stream_mutex held
  const CachedBlock& block_for(size_t shard, int64_t block_in_shard);  // stream_mutex held
};

void PairDataset::Impl::find_shards(const PairDatasetOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(directory, ec))
    throw Error(str("dataset directory '", directory,
                    "' does not exist or is not a directory (expected the --out directory of "
                    "'transteleop dataset generate')"));
  std::vector<std::string> paths;
  for (auto it = fs::recursive_directory_iterator(directory, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec) && it->path().extension() == ".h5") paths.push_back(it->path().string());
  }
  if (ec) throw Error(str("dataset directory '", directory, "': cannot be listed: ", ec.message()));
  std::sort(paths.begin(), paths.end());

  struct Found {
    std::string path;
    ShardInfo info;
  };
  std::vector<Found> all;
  for (const std::string& path : paths) {
    std::string why;
    std::optional<ShardInfo> info = read_shard_info(path, &why);
    if (!info)
      throw Error(str("dataset directory '", directory, "': '", path,
                      "' is not a readable shard: ", why, " (remove it, or regenerate it)"));
    if (!info->complete)
      throw Error(str("dataset directory '", directory, "': shard '", path,
                      "' is not marked complete (an interrupted generator?); rerun "
                      "'transteleop dataset generate' on this directory"));
    all.push_back({path, *info});
  }
  if (all.empty())
    throw Error(str("dataset directory '", directory,
                    "' holds no shards (*.h5 files); expected the --out directory of "
                    "'transteleop dataset generate'"));

  // One dataset: one generator config, one shard count, each shard index once.
  std::map<int64_t, const Found*> by_index;
  for (const Found& f : all) {
    const Found& first = all.front();
    if (f.info.generator_config != first.info.generator_config)
      throw Error(str("dataset directory '", directory, "': shards '", first.path, "' and '",
                      f.path, "' were made with different generator configs (shards of two "
                      "datasets mixed in one directory; keep one dataset per directory)"));
    if (f.info.num_shards != first.info.num_shards)
      throw Error(str("dataset directory '", directory, "': shards '", first.path, "' and '",
                      f.path, "' disagree on num_shards (", first.info.num_shards, " vs ",
                      f.info.num_shards, ")"));
    auto [it, inserted] = by_index.emplace(f.info.shard_index, &f);
    if (!inserted)
      throw Error(str("dataset directory '", directory, "': shard index ", f.info.shard_index,
                      " appears twice ('", it->second->path, "' and '", f.path,
                      "'); remove the copy"));
  }
  generator_config = all.front().info.generator_config;

  std::set<std::string> splits_found;
  for (const auto& [index, f] : by_index) {  // shard_index order
    splits_found.insert(f->info.split);
    if (f->info.split != split) continue;
    DatasetShard shard;
    shard.path = f->path;
    shard.relative_path = fs::path(f->path).lexically_relative(directory).generic_string();
    shard.shard_index = index;
    shard.count = f->info.count;
    shard.first = size;
    shard.first_block = shards.empty() ? 0
                                       : shards.back().first_block +
                                             (shards.back().count + kStreamBlockSamples - 1) /
                                                 kStreamBlockSamples;
    size += shard.count;
    shards.push_back(shard);
  }
  if (shards.empty()) {
    std::string found;
    for (const std::string& s : splits_found) found += str(found.empty() ? "" : ", ", "'", s, "'");
    throw Error(str("dataset directory '", directory, "': no shard of split '", split, "' (",
                    all.size(), " shards found, of split ", found,
                    "); expected a split of 'train', 'val' or 'test'"));
  }

  Fnv1a hash;
  hash.add(split);
  hash.add(generator_config);
  for (const DatasetShard& shard : shards) {
    hash.add(shard.relative_path);
    hash.add_int(shard.shard_index);
    hash.add_int(shard.count);
    const std::vector<uint32_t> crcs = read_stored_crcs(shard.path, shard.count);
    for (uint32_t c : crcs) hash.add_int(c);
  }
  static const char* kHex = "0123456789abcdef";
  fingerprint.assign(16, '0');
  for (int i = 0; i < 16; ++i) fingerprint[i] = kHex[(hash.h >> (60 - 4 * i)) & 15];

  const bool fits = size <= options.ram_budget_bytes / kRamBytesPerSample;
  in_ram = options.storage == PairDatasetOptions::Storage::kRam ||
           (options.storage == PairDatasetOptions::Storage::kAuto && fits);
}

void PairDataset::Impl::load_into_ram() {
  ram.resize(size);
  Pair pair = make_empty_pair();
  for (const DatasetShard& shard : shards) {
    ShardReader reader(shard.path);
    if (reader.size() != shard.count)
      throw Error(str("shard '", shard.path, "': count changed from ", shard.count, " to ",
                      reader.size(), " while the dataset was opened"));
    for (int64_t i = 0; i < shard.count; ++i) {
      reader.read(i, &pair);
      ram.put(shard.first + i, pair);
    }
  }
}

ShardReader& PairDataset::Impl::reader_for(size_t shard) {
  OpenShard* slot = &open_shards[0];
  for (OpenShard& o : open_shards) {
    if (o.shard == int64_t(shard)) {
      o.last_used = ++tick;
      return *o.reader;
    }
    if (o.last_used < slot->last_used) slot = &o;
  }
  slot->reader.reset();
  slot->shard = -1;
  ShardReader reader(shards[shard].path);
  if (reader.size() != shards[shard].count)
    throw Error(str("shard '", shards[shard].path, "': count changed from ", shards[shard].count,
                    " to ", reader.size(), " while the dataset was open"));
  slot->reader.emplace(std::move(reader));
  slot->shard = int64_t(shard);
  slot->last_used = ++tick;
  return *slot->reader;
}

const PairDataset::Impl::CachedBlock& PairDataset::Impl::block_for(size_t shard,
                                                                   int64_t block_in_shard) {
  const int64_t block = shards[shard].first_block + block_in_shard;
  CachedBlock* slot = &blocks[0];
  for (CachedBlock& b : blocks) {
    if (b.block == block) {
      b.last_used = ++tick;
      return b;
    }
    if (b.last_used < slot->last_used) slot = &b;
  }
  slot->block = -1;
  ShardReader& reader = reader_for(shard);
  const int64_t begin = block_in_shard * kStreamBlockSamples;
  const int64_t n = std::min<int64_t>(kStreamBlockSamples, shards[shard].count - begin);
  slot->samples.resize(kStreamBlockSamples);  // every block the same size: no reallocation
  for (int64_t i = 0; i < n; ++i) {
    reader.read(begin + i, &stream_pair);  // in file order: one decode of the block
    slot->samples.put(i, stream_pair);
  }
  slot->block = block;
  slot->last_used = ++tick;
  ++blocks_read;
  return *slot;
}

PairDataset::PairDataset(const std::string& directory, const PairDatasetOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.directory = directory;
  m.split = options.split;
  m.find_shards(options);
  TT_CHECK(options.stream_cache_blocks >= 1, "stream_cache_blocks ", options.stream_cache_blocks);
  if (m.in_ram) {
    m.load_into_ram();
  } else {
    m.blocks.resize(size_t(options.stream_cache_blocks));
    m.open_shards.resize(kStreamOpenShards);
  }
}

PairDataset::~PairDataset() = default;

const std::string& PairDataset::directory() const { return impl_->directory; }
const std::string& PairDataset::split() const { return impl_->split; }
int64_t PairDataset::size() const { return impl_->size; }
bool PairDataset::in_ram() const { return impl_->in_ram; }
const std::vector<DatasetShard>& PairDataset::shards() const { return impl_->shards; }
const std::string& PairDataset::generator_config() const { return impl_->generator_config; }
const std::string& PairDataset::fingerprint() const { return impl_->fingerprint; }

const DatasetShard& PairDataset::shard_of(int64_t index, int64_t* index_in_shard) const {
  const std::vector<DatasetShard>& shards = impl_->shards;
  TT_CHECK(index >= 0 && index < impl_->size, "sample ", index, " out of range [0, ", impl_->size, ")");
  // The last shard whose first sample is <= index (empty shards have first == the next's first).
  auto it = std::upper_bound(shards.begin(), shards.end(), index,
                             [](int64_t i, const DatasetShard& s) { return i < s.first; });
  --it;  // it->first <= index < next->first = it->first + it->count, so it is not empty
  if (index_in_shard != nullptr) *index_in_shard = index - it->first;
  return *it;
}

int64_t PairDataset::blocks_read() const {
  std::lock_guard<std::mutex> lock(impl_->stream_mutex);
  return impl_->blocks_read;
}

SampleView PairDataset::sample(int64_t index, Pair* scratch) const {
  Impl& m = *impl_;
  if (m.in_ram) {
    TT_CHECK(index >= 0 && index < m.size, "sample ", index, " out of range [0, ", m.size, ")");
    return m.ram.view(index);
  }
  int64_t local = 0;
  const DatasetShard& shard = shard_of(index, &local);
  ensure_crop(&scratch->human_crop);
  ensure_crop(&scratch->robot_crop);
  {
    // Copied out under the lock: another thread may evict the block right after.
    std::lock_guard<std::mutex> lock(m.stream_mutex);
    const Impl::CachedBlock& block =
        m.block_for(size_t(&shard - m.shards.data()), local / kStreamBlockSamples);
    const SampleView v = block.samples.view(local % kStreamBlockSamples);
    std::memcpy(scratch->human_crop.ptr<float>(0), v.human, kCropPixels * sizeof(float));
    std::memcpy(scratch->robot_crop.ptr<float>(0), v.robot, kCropPixels * sizeof(float));
    std::copy(v.joints_rad, v.joints_rad + kPairNumJoints, scratch->joints_rad.begin());
    scratch->robot_keypoints_px = *v.robot_keypoints_px;
  }
  SampleView view;
  view.human = scratch->human_crop.ptr<float>(0);
  view.robot = scratch->robot_crop.ptr<float>(0);
  view.joints_rad = scratch->joints_rad.data();
  view.robot_keypoints_px = &scratch->robot_keypoints_px;
  return view;
}

}  // namespace transteleop
