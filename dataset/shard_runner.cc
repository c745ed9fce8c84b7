#include "dataset/shard_runner.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.h"
#include "dataset/shard_reader.h"

namespace transteleop {

namespace fs = std::filesystem;

void StageTimes::add(const std::string& stage, double s) {
  for (auto& [name, total] : seconds) {
    if (name == stage) {
      total += s;
      return;
    }
  }
  seconds.emplace_back(stage, s);
}

StageTimes& StageTimes::operator+=(const StageTimes& other) {
  for (const auto& [name, s] : other.seconds) add(name, s);
  return *this;
}

double StageTimes::total() const {
  double t = 0;
  for (const auto& [name, s] : seconds) t += s;
  return t;
}

std::string shard_file_path(const std::string& out_dir, const std::string& split, int64_t shard) {
  char name[32];
  std::snprintf(name, sizeof(name), "shard-%05lld.h5", static_cast<long long>(shard));
  return (fs::path(out_dir) / split / name).string();
}

ShardRange parse_shard_range(const std::string& text, int64_t num_shards) {
  auto parse_number = [&](const std::string& part, int64_t fallback) -> int64_t {
    if (part.empty()) return fallback;
    size_t used = 0;
    long long value = 0;
    try {
      value = std::stoll(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != part.size() || value < 0)
      throw Error(str("--shards '", text, "': '", part, "' is not a shard index (a number >= 0); "
                      "expected A:B, A:, :B or K"));
    return value;
  };
  ShardRange range;
  const size_t colon = text.find(':');
  if (colon == std::string::npos) {
    range.begin = parse_number(text, 0);
    range.end = range.begin + 1;
    if (text.empty()) throw Error("--shards is empty; expected A:B, A:, :B or K");
  } else {
    range.begin = parse_number(text.substr(0, colon), 0);
    range.end = parse_number(text.substr(colon + 1), num_shards);
  }
  if (range.begin > range.end || range.end > num_shards)
    throw Error(str("--shards '", text, "' is [", range.begin, ", ", range.end,
                    "), which is not inside the config's shards [0, ", num_shards, ")"));
  return range;
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Clears everything but the crop buffers, so a maker that forgets a field cannot leak the
// previous slot's value into this one.
void reset_pair(Pair* pair) {
  if (pair->human_crop.rows != kPairCropSizePx || pair->human_crop.cols != kPairCropSizePx ||
      pair->robot_crop.rows != kPairCropSizePx || pair->robot_crop.cols != kPairCropSizePx) {
    *pair = make_empty_pair();
    return;
  }
  cv::Mat1f human = pair->human_crop, robot = pair->robot_crop;
  *pair = Pair{};
  human.setTo(1.0f);
  robot.setTo(1.0f);
  pair->human_crop = human;
  pair->robot_crop = robot;
  for (auto& p : pair->robot_keypoints_px) p.setZero();
  for (auto& p : pair->human_keypoints_camera_m) p.setZero();
}

// The state shared by the writer and the workers. Slot g (0..total) of the flattened job lives
// in ring[g % ring.size()] from the moment a worker takes it until the writer has appended it.
struct Pipeline {
  struct Slot {
    Pair pair = make_empty_pair();
    SlotOutcome outcome;
    bool ready = false;
  };
  std::mutex mutex;
  std::condition_variable slot_ready;  // workers -> writer
  std::condition_variable slot_free;   // writer -> workers
  std::vector<Slot> ring;
  int64_t next = 0;       // next slot a worker takes
  int64_t consumed = 0;   // slots the writer has finished with
  bool stop = false;
  std::exception_ptr error;
  StageTimes stages;

  void fail(std::exception_ptr e) {
    std::lock_guard lock(mutex);
    if (!error) error = e;
    stop = true;
    slot_ready.notify_all();
    slot_free.notify_all();
  }
};

}  // namespace

RunReport run_shards(const ShardPlan& plan, const PairMakerFactory& make_maker,
                     const std::string& out_dir, const RunOptions& options) {
  TT_CHECK(options.threads >= 1, "threads must be >= 1, got ", options.threads);
  TT_CHECK(options.shards.begin >= 0 && options.shards.begin <= options.shards.end &&
               options.shards.end <= plan.num_shards,
           "shard range out of the plan");
  const Clock::time_point start = Clock::now();
  RunReport report;
  FILE* log = options.log;

  // What the shards written now store: the plan's config, or its legacy form when the directory
  // already holds complete shards of that form (so the directory stays of one config).
  std::string stored_config = plan.generator_config;
  bool seen_current = false, seen_legacy = false;
  auto shard_info = [&](int64_t k) {
    ShardInfo info;
    info.generator_config = stored_config;
    info.source_revision = plan.source_revision;
    info.shard_index = k;
    info.num_shards = plan.num_shards;
    info.split = plan.split(k);
    info.origin = plan.origin;
    info.capacity = plan.capacity(k);
    return info;
  };

  // 1. Which shards need making: a complete shard of the same job is kept.
  std::vector<int64_t> todo;
  for (int64_t k = options.shards.begin; k < options.shards.end; ++k) {
    const std::string path = shard_file_path(out_dir, plan.split(k), k);
    std::error_code ec;
    fs::create_directories(fs::path(path).parent_path(), ec);
    if (ec)
      throw Error(str("cannot create the directory '", fs::path(path).parent_path().string(),
                      "': ", ec.message()));
    if (fs::exists(path)) {
      std::string why;
      const std::optional<ShardInfo> info = read_shard_info(path, &why);
      const bool current = info && info->generator_config == plan.generator_config;
      const bool legacy = info && !current && !plan.legacy_generator_config.empty() &&
                          info->generator_config == plan.legacy_generator_config;
      if (info && info->complete && !current && !legacy)
        throw Error(str("shard '", path, "' was made with another generator config; write this "
                        "config to another --out directory, or delete that shard to remake it"));
      if (info && info->complete) {
        seen_current = seen_current || current;
        seen_legacy = seen_legacy || legacy;
      }
      if (info && info->complete && info->shard_index == k && info->capacity == plan.capacity(k) &&
          info->count <= info->capacity) {
        ++report.shards_skipped;
        continue;
      }
      if (log != nullptr)
        std::fprintf(log, "shard %lld: '%s' is not a complete shard of this job (%s); redoing it\n",
                     static_cast<long long>(k), path.c_str(),
                     info ? "its attributes disagree" : why.c_str());
    }
    todo.push_back(k);
  }
  if (seen_legacy) {
    if (seen_current)
      throw Error(str("'", out_dir, "' holds complete shards of this config written both before and after "
                      "shards recorded their input files; delete the older ones to remake them"));
    stored_config = plan.legacy_generator_config;
    if (log != nullptr && !todo.empty())
      std::fprintf(log, "the complete shards here predate the input-file record of the config; the new "
                        "ones are written in the same form\n");
  }

  // 2. The flattened slots: shard todo[s] owns slots [slot_begin[s], slot_begin[s + 1]).
  std::vector<int64_t> slot_begin = {0};
  for (int64_t k : todo) slot_begin.push_back(slot_begin.back() + plan.capacity(k));
  const int64_t total = slot_begin.back();
  if (log != nullptr && report.shards_skipped > 0)
    std::fprintf(log, "%lld complete shard(s) kept, %zu to make\n",
                 static_cast<long long>(report.shards_skipped), todo.size());

  Pipeline pipe;
  pipe.ring.resize(size_t(std::max(8, 4 * options.threads)));
  const int64_t window = int64_t(pipe.ring.size());

  auto locate = [&](int64_t g, size_t* s, int64_t* index) {
    *s = size_t(std::upper_bound(slot_begin.begin(), slot_begin.end(), g) - slot_begin.begin()) - 1;
    *index = g - slot_begin[*s];
  };

  auto worker = [&] {
    try {
      std::unique_ptr<PairMaker> maker = make_maker();
      while (true) {
        int64_t g = 0;
        {
          std::unique_lock lock(pipe.mutex);
          if (pipe.stop || pipe.next >= total) break;
          g = pipe.next++;
          pipe.slot_free.wait(lock, [&] { return pipe.stop || g < pipe.consumed + window; });
          if (pipe.stop) break;
        }
        Pipeline::Slot& slot = pipe.ring[size_t(g % window)];
        size_t s = 0;
        int64_t index = 0;
        locate(g, &s, &index);
        reset_pair(&slot.pair);
        const SlotOutcome outcome = maker->make(todo[s], index, &slot.pair);
        {
          std::lock_guard lock(pipe.mutex);
          slot.outcome = outcome;
          slot.ready = true;
        }
        pipe.slot_ready.notify_all();
      }
      std::lock_guard lock(pipe.mutex);
      pipe.stages += maker->stage_times();
    } catch (...) {
      pipe.fail(std::current_exception());
    }
  };

  // Empty shards have no slots: write them now.
  for (int64_t k : todo) {
    if (plan.capacity(k) != 0) continue;
    ShardWriter writer(shard_file_path(out_dir, plan.split(k), k), shard_info(k), plan.write);
    writer.finish({});
    ++report.shards_written;
  }

  std::vector<std::thread> threads;
  if (total > 0)
    for (int t = 0; t < options.threads; ++t) threads.emplace_back(worker);
  auto join_all = [&] {
    for (std::thread& t : threads)
      if (t.joinable()) t.join();
  };

  try {
    ProgressBar progress(options.label, total, "pairs", log, log ? options.progress : ProgressStyle::kSilent);
    std::unique_ptr<ShardWriter> writer;
    RejectCounts shard_rejected;
    for (int64_t g = 0; g < total; ++g) {
      Pipeline::Slot& slot = pipe.ring[size_t(g % window)];
      {
        std::unique_lock lock(pipe.mutex);
        pipe.slot_ready.wait(lock, [&] { return pipe.stop || slot.ready; });
        if (pipe.error) break;
      }
      size_t s = 0;
      int64_t index = 0;
      locate(g, &s, &index);
      const int64_t k = todo[s];
      const Clock::time_point write_start = Clock::now();
      if (index == 0) {
        writer = std::make_unique<ShardWriter>(shard_file_path(out_dir, plan.split(k), k),
                                               shard_info(k), plan.write);
        shard_rejected = {};
      }
      if (slot.outcome.accepted) writer->append(slot.pair);
      shard_rejected += slot.outcome.rejected;
      report.rejected += slot.outcome.rejected;
      if (slot.outcome.accepted) ++report.pairs_written;
      if (index + 1 == plan.capacity(k)) {
        writer->finish(shard_rejected);
        writer.reset();
        ++report.shards_written;
      }
      report.write_seconds += seconds_since(write_start);
      {
        std::lock_guard lock(pipe.mutex);
        slot.ready = false;
        pipe.consumed = g + 1;
      }
      pipe.slot_free.notify_all();
      progress.advance();
    }
    if (pipe.error) {
      writer.reset();  // removes the partial file
      progress.finish();
    }
  } catch (...) {
    pipe.fail(std::current_exception());
  }
  {
    std::lock_guard lock(pipe.mutex);
    pipe.stop = true;
  }
  pipe.slot_free.notify_all();
  join_all();
  if (pipe.error) std::rethrow_exception(pipe.error);
  report.stages = pipe.stages;
  report.seconds = seconds_since(start);
  return report;
}

}  // namespace transteleop
