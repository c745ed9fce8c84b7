#include "train/data/batch_loader.h"

#include <atomic>
#include <condition_variable>
#include <cstring>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "core/error.h"
#include "train/data/sample_order.h"

namespace transteleop {

namespace {

void swap_batches(Batch* a, Batch* b) {
  std::swap(a->human, b->human);
  std::swap(a->robot, b->robot);
  std::swap(a->alpha, b->alpha);
  std::swap(a->joints, b->joints);
  std::swap(a->sample_index, b->sample_index);
  std::swap(a->global_offset, b->global_offset);
  std::swap(a->global_size, b->global_size);
}

}  // namespace

struct BatchLoader::Impl {
  const PairDataset& dataset;
  BatchLoaderOptions options;
  int64_t steps = 0;  // per epoch

  // The ring of prepared batches: slot k % prefetch holds the k-th batch since the last seek.
  struct Slot {
    Batch batch;
    BatchPosition position;
    std::exception_ptr error;
    bool ready = false;
  };
  std::vector<Slot> slots;
  std::mutex mutex;
  std::condition_variable changed;
  int64_t consumed = 0;  // batches handed over since the last seek (guarded by mutex)
  std::atomic<bool> stop{false};
  BatchPosition start;   // of the current run of the worker
  std::thread worker;

  // Worker-only state.
  std::vector<int64_t> order;
  int64_t order_epoch = -1;
  std::vector<int64_t> shard_counts;  // of the dataset, for the windowed order
  Pair scratch = make_empty_pair();

  Impl(const PairDataset& d, const BatchLoaderOptions& o) : dataset(d), options(o) {}

  BatchPosition advance(BatchPosition p) const {
    return ++p.step < steps ? p : BatchPosition{p.epoch + 1, 0};
  }

  void fill(BatchPosition p, Batch* batch);
  void run();
  void launch(BatchPosition from);
  void halt();
};

void BatchLoader::Impl::fill(BatchPosition p, Batch* batch) {
  const int64_t n = dataset.size(), B = options.batch_size;
  if (order_epoch != p.epoch) {
    if (options.shuffle && options.shuffle_window_blocks > 0) {
      epoch_order_windowed(shard_counts, kStreamBlockSamples, options.shuffle_window_blocks,
                           options.seed, p.epoch, &order);
    } else {
      epoch_order(n, options.seed, p.epoch, options.shuffle, &order);
    }
    order_epoch = p.epoch;
  }
  const int64_t global_begin = p.step * B;
  const int64_t global_size = std::min(B, n - global_begin);
  const RankSlice slice = rank_slice(global_size, options.rank, options.num_ranks);
  const int count = int(slice.count);
  batch->human.resize({count, 1, kPairCropSizePx, kPairCropSizePx});
  batch->robot.resize({count, 1, kPairCropSizePx, kPairCropSizePx});
  batch->alpha.resize({count, 1, kPairCropSizePx, kPairCropSizePx});
  batch->joints.resize({count, kPairNumJoints});
  batch->sample_index.resize(size_t(count));
  batch->global_offset = slice.offset;
  batch->global_size = global_size;
  for (int i = 0; i < count && !stop.load(std::memory_order_relaxed); ++i) {
    const int64_t position = global_begin + slice.offset + i;
    const int64_t index = order[size_t(position)];
    SampleView v;
    try {
      v = dataset.sample(index, &scratch);
    } catch (const Error& e) {
      throw Error(str("loading epoch ", p.epoch, " step ", p.step, ", dataset sample ", index,
                      " of '", dataset.directory(), "' (split '", dataset.split(), "'): ",
                      e.what()));
    }
    float* human = batch->human.data() + int64_t(i) * kCropPixels;
    if (options.augment) {
      augment_human(v.human, options.augmentation, augment_seed(options.seed, p.epoch, position),
                    human);
    } else {
      std::memcpy(human, v.human, sizeof(float) * kCropPixels);
    }
    std::memcpy(batch->robot.data() + int64_t(i) * kCropPixels, v.robot, sizeof(float) * kCropPixels);
    const cv::Mat1f alpha = alpha_map(*v.robot_keypoints_px);
    std::memcpy(batch->alpha.data() + int64_t(i) * kCropPixels, alpha.ptr<float>(0),
                sizeof(float) * kCropPixels);
    std::memcpy(batch->joints.data() + int64_t(i) * kPairNumJoints, v.joints_rad,
                sizeof(float) * kPairNumJoints);
    batch->sample_index[size_t(i)] = index;
  }
}

void BatchLoader::Impl::run() {
  BatchPosition p = start;
  for (int64_t k = 0;; ++k) {
    Slot* slot = nullptr;
    {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return stop.load() || k - consumed < int64_t(slots.size()); });
      if (stop.load()) return;
      slot = &slots[size_t(k % int64_t(slots.size()))];
    }
    // The slot is the worker's until it is marked ready: the consumer only reads ready slots.
    std::exception_ptr error;
    try {
      fill(p, &slot->batch);
    } catch (...) {
      error = std::current_exception();
    }
    {
      std::lock_guard<std::mutex> lock(mutex);
      slot->position = p;
      slot->error = error;
      slot->ready = true;
    }
    changed.notify_all();
    if (error) return;  // the consumer rethrows it when it gets there
    p = advance(p);
  }
}

void BatchLoader::Impl::launch(BatchPosition from) {
  TT_CHECK(from.epoch >= 0 && from.step >= 0 && from.step < steps, "batch position (epoch ",
           from.epoch, ", step ", from.step, ") outside [0, ", steps, ") steps");
  start = from;
  consumed = 0;
  for (Slot& s : slots) {
    s.ready = false;
    s.error = nullptr;
  }
  stop.store(false);
  worker = std::thread([this] { run(); });
}

void BatchLoader::Impl::halt() {
  {
    std::lock_guard<std::mutex> lock(mutex);
    stop.store(true);
  }
  changed.notify_all();
  if (worker.joinable()) worker.join();
}

BatchLoader::BatchLoader(const PairDataset& dataset, const BatchLoaderOptions& options,
                         BatchPosition start)
    : impl_(std::make_unique<Impl>(dataset, options)) {
  TT_CHECK(options.batch_size >= 1, "batch size ", options.batch_size);
  TT_CHECK(options.num_ranks >= 1 && options.rank >= 0 && options.rank < options.num_ranks,
           "rank ", options.rank, " of ", options.num_ranks);
  TT_CHECK(options.prefetch >= 1, "prefetch ", options.prefetch);
  TT_CHECK(options.shuffle_window_blocks >= 0, "shuffle_window_blocks ", options.shuffle_window_blocks);
  for (const DatasetShard& s : dataset.shards()) impl_->shard_counts.push_back(s.count);
  augment_draw(options.augmentation, 0);  // checks the rotation range
  impl_->steps = transteleop::steps_per_epoch(dataset.size(), options.batch_size, options.drop_last);
  if (impl_->steps == 0)
    throw Error(str("dataset '", dataset.directory(), "' (split '", dataset.split(), "') has ",
                    dataset.size(), " samples, ",
                    options.drop_last ? str("fewer than one batch of ", options.batch_size, " (drop_last)")
                                      : std::string("none to batch"),
                    "; use a smaller batch or more shards"));
  impl_->slots.resize(size_t(options.prefetch));
  impl_->launch(start);
}

BatchLoader::~BatchLoader() { impl_->halt(); }

const BatchLoaderOptions& BatchLoader::options() const { return impl_->options; }
int64_t BatchLoader::steps_per_epoch() const { return impl_->steps; }

BatchPosition BatchLoader::position() const {
  Impl& m = *impl_;
  std::lock_guard<std::mutex> lock(m.mutex);
  BatchPosition p = m.start;
  // consumed is at most a few per epoch boundary crossing; step arithmetic instead of a loop.
  const int64_t total = p.step + m.consumed;
  return {p.epoch + total / m.steps, total % m.steps};
}

void BatchLoader::seek(BatchPosition start) {
  impl_->halt();
  impl_->launch(start);
}

BatchPosition BatchLoader::next(Batch* batch) {
  Impl& m = *impl_;
  Impl::Slot* slot = nullptr;
  {
    std::unique_lock<std::mutex> lock(m.mutex);
    slot = &m.slots[size_t(m.consumed % int64_t(m.slots.size()))];
    m.changed.wait(lock, [&] { return slot->ready; });
    if (slot->error) std::rethrow_exception(slot->error);
  }
  // The worker does not touch a ready slot, so the swap needs no lock.
  swap_batches(batch, &slot->batch);
  const BatchPosition p = slot->position;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    slot->ready = false;
    ++m.consumed;
  }
  m.changed.notify_all();
  return p;
}

}  // namespace transteleop
