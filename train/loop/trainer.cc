#include "train/loop/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/progress.h"
#include "core/thread_pool.h"
#include "nn/kernels/gemm.h"
#include "train/data/batch_loader.h"
#include "train/data/pair_dataset.h"
#include "train/loop/gradient_average.h"
#include "train/loop/run_checkpoints.h"
#include "train/loop/run_curve.h"
#include "train/loop/run_log.h"
#include "train/loop/train_config.h"
#include "train/loop/validation.h"
#include "train/model/model.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

void say(std::FILE* out, const std::string& text) {
  if (out) std::fprintf(out, "%s\n", text.c_str()), std::fflush(out);
}

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void check_batch_split(const TrainConfig& cfg, int ranks) {
  const int64_t batch_size = cfg.loop.batch_size;
  if (batch_size % ranks != 0)
    throw Error(str(cfg.path, " (section train): batch_size ", batch_size,
                    " must be a multiple of the number of ranks (", ranks,
                    "), so that every rank holds the same share"));
  if (batch_size / ranks < 1)
    throw Error(str(cfg.path, ": batch_size ", batch_size, " is smaller than the rank count"));
}

PairDataset open_split(const std::string& data_dir, const DataConfig& data,
                       const std::string& split) {
  PairDatasetOptions o;
  o.ram_budget_bytes = int64_t(data.ram_budget_gb * double(int64_t(1) << 30));
  o.split = split;
  return PairDataset(data_dir, o);
}

BatchLoaderOptions train_loader_options(const TrainConfig& cfg, int rank, int ranks) {
  BatchLoaderOptions o;
  o.batch_size = cfg.loop.batch_size;
  o.rank = rank;
  o.num_ranks = ranks;
  o.seed = cfg.loop.seed;
  o.augmentation = cfg.data.augment;
  o.augment = cfg.data.augment.depth_jitter || cfg.data.augment.rotation;
  o.prefetch = cfg.data.prefetch;
  o.shuffle_window_blocks = cfg.data.shuffle_window_blocks;
  return o;
}

// The step's loss terms as means over the ranks (each rank's is the mean over its slice), and
// whether a stop was requested on any rank: one all-reduce.
struct RankMeans {
  std::vector<std::string> names;
  std::vector<double> values;
  bool stop_requested = false;
};

RankMeans mean_over_ranks(Collective* coll, const std::vector<LossTerm>& terms, bool stop_here) {
  const int ranks = coll ? coll->size() : 1;
  RankMeans m;
  m.values.resize(terms.size() + 1);
  for (size_t i = 0; i < terms.size(); ++i) {
    m.names.push_back(terms[i].name);
    m.values[i] = terms[i].value / ranks;
  }
  m.values.back() = stop_here ? 1.0 : 0.0;
  if (coll) coll->allreduce_sum(m.values.data(), int64_t(m.values.size()));
  m.stop_requested = m.values.back() > 0;
  m.values.pop_back();
  return m;
}

// True on every rank when it is true on any, so that every rank stops at the same step.
bool on_any_rank(Collective* coll, bool value) {
  if (!coll) return value;
  double v = value ? 1 : 0;
  coll->allreduce_sum(&v, 1);
  return v > 0;
}

// The progress bar's status text: where the step was, and its losses.
std::string step_status(BatchPosition pos, int64_t epochs, int64_t steps_per_epoch,
                        const RankMeans& m) {
  std::string status =
      str("epoch ", pos.epoch + 1, "/", epochs, " step ", pos.step + 1, "/", steps_per_epoch);
  for (size_t i = 0; i < m.values.size(); ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "  %s %.4g", m.names[i].c_str(), m.values[i]);
    status += buf;
  }
  return status;
}

std::string start_message(const std::string& kind, const PairDataset& train_set,
                          const PairDataset& val_set, int64_t steps_per_epoch,
                          const LoopConfig& loop, int threads, int ranks,
                          const CheckpointMeta* resumed) {
  return str("training ", kind, " on ", train_set.size(), " pairs (",
             train_set.in_ram() ? "in RAM" : "streamed", "), validating on ", val_set.size(), "; ",
             steps_per_epoch, " steps of ", loop.batch_size, " per epoch, ", loop.epochs,
             " epochs, ", threads, " thread(s)", ranks > 1 ? str(" x ", ranks, " ranks") : "",
             resumed
                 ? str("; resuming at epoch ", resumed->epoch + 1, " step ", resumed->step_in_epoch)
                 : "");
}

std::string summary_message(const TrainRunResult& result, const CheckpointMeta& meta,
                            BatchPosition position, int64_t epochs, const fs::path& run,
                            const RunCheckpoints& checkpoints) {
  return str(result.finished      ? "finished"
             : result.interrupted ? "stopped on request"
                                  : "stopped (budget)",
             " after ", meta.global_step, " steps (epoch ",
             std::min<int64_t>(position.epoch + 1, epochs), "); ",
             meta.best_epoch >= 0 ? str("best val mean joint error ", meta.best_val_error_rad,
                                        " rad (epoch ", meta.best_epoch + 1, ")")
                                  : std::string("no validation yet (it runs at epoch ends)"),
             "\n  run:        ", run.string(),
             "\n  curves:     ", (run / "loss_curve.png").string(), ", ",
             (run / "log.csv").string(), "\n  checkpoint: ", checkpoints.last_path().string(),
             checkpoints.has_best() ? ", best: " + checkpoints.best_path().string() : std::string(),
             result.finished ? "" : "\n  continue with --resume");
}

}  // namespace

TrainRunResult run_training(const TrainRunOptions& o) {
  // 1. The config, the rank layout and the run directory are checked before anything is read.
  const TrainConfig cfg = read_train_config(o.config_path);
  const LoopConfig& loop = cfg.loop;
  Collective* coll = o.collective;
  const int rank = coll ? coll->rank() : 0, ranks = coll ? coll->size() : 1;
  const bool lead = rank == 0;  // validates and writes RUN
  std::FILE* out = lead ? o.out : nullptr;
  check_batch_split(cfg, ranks);
  const fs::path run(o.run_dir);
  const RunCheckpoints checkpoints(o.run_dir, o.resume);

  // 2. Data; the model initialised from the seed, then, on --resume, from the checkpoint.
  PairDataset train_set = open_split(o.data_dir, cfg.data, cfg.data.train_split);
  PairDataset val_set = open_split(o.data_dir, cfg.data, cfg.data.val_split);
  Rng rng(loop.seed);
  std::unique_ptr<Model> model = make_model(cfg.model);
  model->init(&rng);
  CheckpointMeta meta;
  meta.model_kind = model->kind();
  meta.config_text = cfg.text;
  meta.data_fingerprint = train_set.fingerprint();
  if (o.resume) {
    meta = checkpoints.resume(model.get(), &rng, train_set.fingerprint(), o.data_dir);
    if (meta.config_text != cfg.text)
      say(out, str("note: ", o.config_path,
                   " differs from the config the run started with; the model structure "
                   "matches, the new loop settings apply"));
    meta.config_text = cfg.text;
  }

  // 3. Threads and kernels.
  int threads = o.threads >= 0 ? o.threads : loop.threads;
  if (threads == 0) threads = std::max(1, int(std::thread::hardware_concurrency()) / ranks);
  ThreadPool pool(threads);
  ExecContext ctx(&pool);
  ctx.bf16 = loop.bf16;
  ctx.winograd = loop.winograd;
  ctx.collective = coll;
  if (loop.bf16 && !bf16_kernels_native())
    say(out,
        str("note: train.bf16 is on, but this CPU has no bf16 matrix kernels in oneDNN (they need "
            "AVX-512); bf16 is emulated (bf16-rounded operands, fp32 products): the same numerics, "
            "slower than fp32"));

  // 4. Batches from the checkpoint's position; validation and the logs on rank 0.
  BatchLoader loader(train_set, train_loader_options(cfg, rank, ranks),
                     {meta.epoch, meta.step_in_epoch});
  const int64_t steps_per_epoch = loader.steps_per_epoch();
  const int64_t max_steps = o.max_steps >= 0 ? o.max_steps : loop.max_steps;
  std::unique_ptr<Validation> validation =
      lead ? std::make_unique<Validation>(val_set, cfg) : nullptr;
  RunLog log;
  if (lead) {
    fs::create_directories(run);
    if (o.resume)
      log = RunLog::resume(run, meta.global_step, meta.epoch);
    else
      std::ofstream(run / "config.yaml") << cfg.text;
  }
  GradientAverage gradient_average(coll);
  const GradReducer reduce = gradient_average.reducer();
  std::vector<StepLr> schedules{cfg.model.optimizer.schedule()};
  if (model->optimizers().size() > 1)
    schedules.push_back(cfg.model.discriminator_optimizer.schedule());

  // 5. The progress bar counts images to the end of the epochs or to max_steps, whichever
  // comes first (from the global step with max_steps, else from the loader's position).
  const int64_t total_steps = max_steps > 0
                                  ? std::min(int64_t(loop.epochs) * steps_per_epoch, max_steps)
                                  : int64_t(loop.epochs) * steps_per_epoch;
  auto steps_done = [&](BatchPosition p) {
    return max_steps > 0 ? meta.global_step : p.epoch * steps_per_epoch + p.step;
  };
  say(out, start_message(model->kind(), train_set, val_set, steps_per_epoch, loop, threads, ranks,
                         o.resume ? &meta : nullptr));
  ProgressBar progress("train", total_steps * loop.batch_size, "img", out);
  progress.start_at(steps_done(loader.position()) * loop.batch_size);
  progress.set_log_every(loop.log_every_steps * loop.batch_size);

  TrainRunResult result;
  result.best_val_error_rad = meta.best_val_error_rad;
  result.last_val_error_rad = NAN;
  const auto t_start = Clock::now();
  Batch batch;
  bool stop = false;
  while (!stop && loader.position().epoch < loop.epochs) {
    // 6. One step: learning rates of the epoch, the batch, the model's step, the losses.
    const BatchPosition pos = loader.position();
    const auto opts = model->optimizers();
    for (size_t k = 0; k < opts.size(); ++k)
      opts[k]->set_lr(schedules[std::min(k, schedules.size() - 1)].lr(int(pos.epoch)));
    loader.next(&batch);
    ctx.sample_offset = batch.global_offset;
    ctx.training = true;
    const std::vector<LossTerm> terms = model->train_step(ctx, batch, &rng, reduce);
    ++meta.global_step;
    const RankMeans losses = mean_over_ranks(coll, terms, o.stop && o.stop->load());
    const BatchPosition next = loader.position();
    const bool epoch_end = next.epoch != pos.epoch;
    if (lead) {
      log.add_step(meta.global_step, pos.epoch, pos.step, opts[0]->lr(), losses.names,
                   losses.values);
      progress.set_status(step_status(pos, loop.epochs, steps_per_epoch, losses));
      progress.advance(loop.batch_size);
    }

    // 7. An epoch end: validation, the logs and the curve, last.ckpt and maybe best.ckpt.
    if (epoch_end) {
      if (lead) {
        progress.show();
        const ValMetrics m = validation->run(*model, &ctx);
        result.last_val_error_rad = m.mean_abs_error_rad();
        log.add_epoch({pos.epoch, meta.global_step, opts[0]->lr(),
                       log.epoch_mean(pos.epoch, "total"), m.mean_abs_error_rad(),
                       m.fraction_max_below(0.2), seconds_since(t_start)});
        log.write_steps(run);
        log.write_epochs(run);
        write_run_curve(log, model->kind(), (run / "loss_curve.png").string());
        progress.message(str("epoch ", pos.epoch + 1, " done: val mean joint error ",
                             m.mean_abs_error_rad(), " rad, max error < 0.2 rad on ",
                             100 * m.fraction_max_below(0.2), "% of ", m.frames(), " frames"));
        checkpoints.save_epoch_end(&meta, *model, rng, loader.position(), pos.epoch,
                                   m.mean_abs_error_rad());
      }
      ++result.epochs_completed;
    }

    // 8. A stop (requested, or a budget spent) and the periodic checkpoint.
    const bool budget = on_any_rank(
        coll, (max_steps > 0 && meta.global_step >= max_steps) ||
                  (loop.max_minutes > 0 && seconds_since(t_start) / 60 >= loop.max_minutes));
    if (losses.stop_requested || budget) {
      stop = true;
      result.interrupted = losses.stop_requested;
    }
    const bool periodic =
        loop.checkpoint_every_steps > 0 && meta.global_step % loop.checkpoint_every_steps == 0;
    if (lead && !epoch_end && (stop || periodic)) {
      log.write_steps(run);
      checkpoints.save_last(&meta, *model, rng, loader.position());
    }
    if (next.epoch >= loop.epochs) result.finished = true;
  }
  progress.finish();
  result.global_step = meta.global_step;
  result.best_val_error_rad = meta.best_val_error_rad;
  if (lead) {
    if (!log.empty()) {
      log.write_steps(run);
      write_run_curve(log, model->kind(), (run / "loss_curve.png").string());
    }
    say(out, summary_message(result, meta, loader.position(), loop.epochs, run, checkpoints));
  }
  return result;
}

}  // namespace transteleop
