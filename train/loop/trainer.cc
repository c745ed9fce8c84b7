#include "train/loop/trainer.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <vector>

#include "core/error.h"
#include "core/thread_pool.h"
#include "nn/kernels/gemm.h"
#include "train/data/batch_loader.h"
#include "train/data/pair_dataset.h"
#include "train/loop/checkpoint.h"
#include "train/loop/loss_curve.h"
#include "train/loop/train_config.h"
#include "train/loop/val_metrics.h"
#include "train/model/model.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

std::string rng_state(const Rng& rng) {
  std::ostringstream os;
  os << rng.engine();
  return os.str();
}
void set_rng_state(Rng* rng, const std::string& state, const std::string& path) {
  std::istringstream is(state);
  is >> rng->engine();
  if (is.fail()) throw Error(str("checkpoint '", path, "': unreadable random generator state"));
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = long(s + 0.5);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

// The CSV files of a run, kept in memory (they are small) and rewritten whole, so that a resume
// drops the rows of steps that are being redone.
struct RunLog {
  std::vector<std::string> step_header, epoch_header;
  std::vector<std::vector<double>> steps, epochs;

  static std::vector<std::vector<double>> read_rows(const fs::path& path, std::vector<std::string>* header) {
    std::vector<std::vector<double>> rows;
    std::ifstream in(path);
    std::string line;
    if (!std::getline(in, line)) return rows;
    header->clear();
    std::stringstream hs(line);
    for (std::string c; std::getline(hs, c, ',');) header->push_back(c);
    while (std::getline(in, line)) {
      std::vector<double> row;
      std::stringstream ls(line);
      for (std::string c; std::getline(ls, c, ',');) row.push_back(std::strtod(c.c_str(), nullptr));
      if (row.size() == header->size()) rows.push_back(std::move(row));
    }
    return rows;
  }
  static void write_rows(const fs::path& path, const std::vector<std::string>& header,
                         const std::vector<std::vector<double>>& rows) {
    const fs::path tmp = path.string() + ".partial";
    {
      std::ofstream out(tmp);
      for (size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
      out << "\n";
      char buf[64];
      for (auto& r : rows) {
        for (size_t i = 0; i < r.size(); ++i) {
          std::snprintf(buf, sizeof buf, "%.9g", r[i]);
          out << (i ? "," : "") << buf;
        }
        out << "\n";
      }
      if (!out) throw Error(str("run log '", path.string(), "': cannot write (is the disk full?)"));
    }
    fs::rename(tmp, path);
  }
};

// A loss term's column in steps.csv.
size_t column(std::vector<std::string>* header, const std::string& name) {
  auto it = std::find(header->begin(), header->end(), name);
  if (it != header->end()) return size_t(it - header->begin());
  header->push_back(name);
  return header->size() - 1;
}

}  // namespace

TrainRunResult run_training(const TrainRunOptions& o) {
  const TrainConfig cfg = read_train_config(o.config_path);
  Collective* coll = o.collective;
  const int rank = coll ? coll->rank() : 0, ranks = coll ? coll->size() : 1;
  const bool lead = rank == 0;
  std::FILE* out = lead ? o.out : nullptr;
  auto say = [&](const std::string& s) {
    if (out) std::fprintf(out, "%s\n", s.c_str()), std::fflush(out);
  };
  const LoopConfig& loop = cfg.loop;
  if (loop.batch_size % ranks != 0)
    throw Error(str(cfg.path, " (section train): batch_size ", loop.batch_size, " must be a multiple "
                    "of the number of ranks (", ranks, "), so that every rank holds the same share"));
  if (loop.batch_size / ranks < 1)
    throw Error(str(cfg.path, ": batch_size ", loop.batch_size, " is smaller than the rank count"));
  const fs::path run(o.run_dir);
  const fs::path last_path = run / "last.ckpt", best_path = run / "best.ckpt";
  if (!o.resume && fs::exists(last_path))
    throw Error(str("run directory '", o.run_dir, "' already holds a run (", last_path.string(),
                    "); pass --resume to continue it, or choose another --out"));
  if (o.resume && !fs::exists(last_path))
    throw Error(str("--resume: run directory '", o.run_dir, "' has no checkpoint (", last_path.string(),
                    " is missing)"));

  // Data.
  PairDatasetOptions dopt;
  dopt.ram_budget_bytes = int64_t(cfg.data.ram_budget_gb * double(int64_t(1) << 30));
  dopt.split = cfg.data.train_split;
  PairDataset train_set(o.data_dir, dopt);
  dopt.split = cfg.data.val_split;
  PairDataset val_set(o.data_dir, dopt);

  // Model, initialised from the seed; then, on --resume, the checkpoint (checked in full first).
  Rng rng(loop.seed);
  std::unique_ptr<Model> model = make_model(cfg.model);
  model->init(&rng);
  CheckpointMeta meta;
  meta.model_kind = model->kind();
  meta.config_text = cfg.text;
  meta.data_fingerprint = train_set.fingerprint();
  if (o.resume) {
    const CheckpointMeta saved = read_checkpoint_meta(last_path.string());
    if (saved.data_fingerprint != train_set.fingerprint())
      throw Error(str("--resume: checkpoint '", last_path.string(), "' was trained on other data "
                      "(fingerprint ", saved.data_fingerprint, "; '", o.data_dir, "' has ",
                      train_set.fingerprint(), ")"));
    meta = load_checkpoint(last_path.string(), *model);
    set_rng_state(&rng, meta.rng_state, last_path.string());
    if (meta.config_text != cfg.text)
      say(str("note: ", o.config_path, " differs from the config the run started with; the model "
              "structure matches, the new loop settings apply"));
    meta.config_text = cfg.text;
  }

  int threads = o.threads >= 0 ? o.threads : loop.threads;
  if (threads == 0) threads = std::max(1, int(std::thread::hardware_concurrency()) / ranks);
  ThreadPool pool(threads);
  ExecContext ctx(&pool);
  ctx.bf16 = loop.bf16;
  ctx.winograd = loop.winograd;
  ctx.collective = coll;
  if (loop.bf16 && !bf16_kernels_native())
    say(str("note: train.bf16 is on, but this CPU has no bf16 matrix kernels in oneDNN (they need "
            "AVX-512); bf16 is emulated (bf16-rounded operands, fp32 products): the same numerics, "
            "slower than fp32"));

  BatchLoaderOptions lopt;
  lopt.batch_size = loop.batch_size;
  lopt.rank = rank;
  lopt.num_ranks = ranks;
  lopt.seed = loop.seed;
  lopt.augmentation = cfg.data.augment;
  lopt.augment = cfg.data.augment.depth_jitter || cfg.data.augment.rotation;
  lopt.prefetch = cfg.data.prefetch;
  lopt.shuffle_window_blocks = cfg.data.shuffle_window_blocks;
  BatchLoader loader(train_set, lopt, {meta.epoch, meta.step_in_epoch});
  const int64_t steps_per_epoch = loader.steps_per_epoch();
  const int64_t max_steps = o.max_steps >= 0 ? o.max_steps : loop.max_steps;

  // Validation batches: rank 0 only, whole val split (or its first max_val_samples), in order.
  std::unique_ptr<BatchLoader> val_loader;
  int64_t val_steps = 0;
  if (lead) {
    BatchLoaderOptions vopt;
    vopt.batch_size = std::min<int64_t>(loop.batch_size, std::max<int64_t>(2, val_set.size()));
    vopt.shuffle = false;
    vopt.augment = false;
    vopt.drop_last = false;
    vopt.prefetch = 1;
    val_loader = std::make_unique<BatchLoader>(val_set, vopt);
    val_steps = val_loader->steps_per_epoch();
    if (cfg.data.max_val_samples > 0)
      val_steps = std::min(val_steps, (cfg.data.max_val_samples + vopt.batch_size - 1) / vopt.batch_size);
  }
  auto validate = [&]() {
    ValMetrics m;
    ctx.training = false;
    Batch vb;
    val_loader->seek({0, 0});
    for (int64_t s = 0; s < val_steps; ++s) {
      val_loader->next(&vb);
      if (vb.size() == 0) continue;
      const Tensor& pred = model->predict_joints(ctx, vb);
      m.add(pred, vb.joints);
    }
    ctx.training = true;
    return m;
  };

  // Run directory and logs (rank 0).
  RunLog log;
  if (lead) {
    fs::create_directories(run);
    if (!o.resume) {
      std::ofstream(run / "config.yaml") << cfg.text;
    } else {
      log.steps = RunLog::read_rows(run / "steps.csv", &log.step_header);
      log.epochs = RunLog::read_rows(run / "log.csv", &log.epoch_header);
      std::erase_if(log.steps, [&](auto& r) { return r.empty() || r[0] > double(meta.global_step); });
      std::erase_if(log.epochs, [&](auto& r) { return r.empty() || r[0] >= double(meta.epoch); });
    }
    if (log.step_header.empty()) log.step_header = {"global_step", "epoch", "step", "lr"};
    if (log.epoch_header.empty())
      log.epoch_header = {"epoch", "global_step", "lr", "train_total", "val_mean_error_rad",
                          "val_frac_max_below_0.2rad", "elapsed_s"};
  }
  auto write_curve = [&]() {
    CurvePanel train_panel{"training loss (per step; " + model->kind() + ")", "step", {}};
    // Long runs: a centred moving mean over 1% of the steps (per-step losses are noisy).
    const size_t n = log.steps.size(), half = n / 200;
    for (size_t c = 4; c < log.step_header.size(); ++c) {
      CurveSeries s{log.step_header[c] + (half ? str(" (mean of ", 2 * half + 1, " steps)") : ""), {}, {}};
      for (size_t i = 0; i < n; ++i) {
        double sum = 0;
        int count = 0;
        for (size_t j = i >= half ? i - half : 0; j <= std::min(n - 1, i + half); ++j)
          if (std::isfinite(log.steps[j][c])) sum += log.steps[j][c], ++count;
        s.x.push_back(log.steps[i][0]);
        s.y.push_back(count ? sum / count : NAN);
      }
      train_panel.series.push_back(std::move(s));
    }
    CurvePanel val_panel{"validation mean joint error (rad, per epoch)", "epoch", {}};
    CurveSeries v{"val mean |error| rad", {}, {}}, t{"train total loss", {}, {}};
    for (auto& r : log.epochs) {
      v.x.push_back(r[0] + 1);
      v.y.push_back(r[4]);
      t.x.push_back(r[0] + 1);
      t.y.push_back(r[3]);
    }
    val_panel.series = {v, t};
    write_curve_png((run / "loss_curve.png").string(), {train_panel, val_panel});
  };
  auto save = [&](const fs::path& path) {
    if (!lead) return;
    meta.rng_state = rng_state(rng);
    const BatchPosition p = loader.position();
    meta.epoch = p.epoch;
    meta.step_in_epoch = p.step;
    write_checkpoint(path.string(), meta, *model);
  };

  // Gradients: the sum over ranks divided by the rank count (every rank holds B / R samples and
  // its loss is the mean over them, so this is the gradient of the global batch mean).
  std::vector<float> flat;
  GradReducer reduce = [&](const std::vector<ParamRef>& params) {
    if (!coll) return;
    int64_t n = 0;
    for (auto& p : params) n += p.grad->size();
    flat.resize(size_t(n));
    int64_t at = 0;
    for (auto& p : params) {
      std::copy(p.grad->data(), p.grad->data() + p.grad->size(), flat.data() + at);
      at += p.grad->size();
    }
    coll->allreduce_sum(flat.data(), n);
    const float inv = 1.0f / float(ranks);
    at = 0;
    for (auto& p : params) {
      for (int64_t i = 0; i < p.grad->size(); ++i) (*p.grad)[i] = flat[size_t(at + i)] * inv;
      at += p.grad->size();
    }
  };

  std::vector<StepLr> schedules{cfg.model.optimizer.schedule()};
  if (model->optimizers().size() > 1) schedules.push_back(cfg.model.discriminator_optimizer.schedule());
  // Epoch accumulators (train loss means for log.csv), rebuilt from steps.csv after a resume.
  std::map<std::string, double> epoch_sum;
  int64_t epoch_count = 0;
  if (lead && o.resume)
    for (auto& r : log.steps)
      if (int64_t(r[1]) == meta.epoch) {
        for (size_t c = 4; c < log.step_header.size(); ++c) epoch_sum[log.step_header[c]] += r[c];
        ++epoch_count;
      }

  TrainRunResult result;
  result.best_val_error_rad = meta.best_val_error_rad;
  result.last_val_error_rad = NAN;
  const auto t_start = Clock::now();
  auto t_rate = t_start;
  int64_t rate_steps = 0;
  double img_per_s = 0;
  const bool tty = out && isatty(fileno(out));
  // The ETA counts to the end of the epochs or to max_steps, whichever comes first.
  const int64_t total_steps = max_steps > 0 ? std::min(int64_t(loop.epochs) * steps_per_epoch, max_steps)
                                            : int64_t(loop.epochs) * steps_per_epoch;
  say(str("training ", model->kind(), " on ", train_set.size(), " pairs (", train_set.in_ram() ? "in RAM" : "streamed",
          "), validating on ", val_set.size(), "; ", steps_per_epoch, " steps of ", loop.batch_size,
          " per epoch, ", loop.epochs, " epochs, ", threads, " thread(s)", ranks > 1 ? str(" x ", ranks, " ranks") : "",
          o.resume ? str("; resuming at epoch ", meta.epoch + 1, " step ", meta.step_in_epoch) : ""));

  Batch batch;
  std::vector<double> term_values;
  bool stop_now = false;
  while (!stop_now && loader.position().epoch < loop.epochs) {
    const BatchPosition pos = loader.position();
    const auto opts = model->optimizers();
    for (size_t k = 0; k < opts.size(); ++k)
      opts[k]->set_lr(schedules[std::min(k, schedules.size() - 1)].lr(int(pos.epoch)));
    loader.next(&batch);
    ctx.sample_offset = batch.global_offset;
    ctx.training = true;
    std::vector<LossTerm> terms = model->train_step(ctx, batch, &rng, reduce);
    ++meta.global_step;
    // Loss terms averaged over the ranks (each is its slice's mean).
    term_values.resize(terms.size() + 1);
    for (size_t i = 0; i < terms.size(); ++i) term_values[i] = terms[i].value / ranks;
    term_values[terms.size()] = o.stop && o.stop->load() ? 1.0 : 0.0;
    if (coll) coll->allreduce_sum(term_values.data(), int64_t(term_values.size()));
    const bool stop_requested = term_values[terms.size()] > 0;
    const BatchPosition next = loader.position();
    const bool epoch_end = next.epoch != pos.epoch;
    if (lead) {
      std::vector<double> row{double(meta.global_step), double(pos.epoch), double(pos.step), opts[0]->lr()};
      const size_t columns_before = log.step_header.size();
      row.resize(columns_before, NAN);
      for (size_t i = 0; i < terms.size(); ++i) {
        const size_t c = column(&log.step_header, terms[i].name);
        if (row.size() <= c) row.resize(c + 1, NAN);
        row[c] = term_values[i];
        epoch_sum[terms[i].name] += term_values[i];
      }
      if (log.step_header.size() != columns_before)
        for (auto& r : log.steps) r.resize(log.step_header.size(), NAN);
      row.resize(log.step_header.size(), NAN);
      log.steps.push_back(std::move(row));
      ++epoch_count;
      ++rate_steps;
      const double dt = std::chrono::duration<double>(Clock::now() - t_rate).count();
      if (dt > 2 || epoch_end) {
        img_per_s = rate_steps * loop.batch_size / dt;
        t_rate = Clock::now();
        rate_steps = 0;
      }
      if (out && (tty || meta.global_step % loop.log_every_steps == 0 || epoch_end)) {
        const int64_t left = max_steps > 0 ? total_steps - meta.global_step
                                           : total_steps - (next.epoch * steps_per_epoch + next.step);
        const double eta = img_per_s > 0 ? left * loop.batch_size / img_per_s : NAN;
        std::string line = str("epoch ", pos.epoch + 1, "/", loop.epochs, " step ", pos.step + 1, "/",
                               steps_per_epoch, " | ",
                               img_per_s > 0 ? str(int(img_per_s * 10) / 10.0) : std::string("-"),
                               " img/s | ETA ", format_duration(eta));
        for (size_t i = 0; i < terms.size(); ++i) {
          char buf[64];
          std::snprintf(buf, sizeof buf, " %s %.4g", terms[i].name.c_str(), term_values[i]);
          line += buf;
        }
        if (tty) std::fprintf(out, "\r%-130s", line.c_str());
        else std::fprintf(out, "%s\n", line.c_str());
        std::fflush(out);
      }
    }
    if (epoch_end) {
      if (tty) std::fprintf(out, "\n");
      ValMetrics m;
      if (lead) {
        m = validate();
        result.last_val_error_rad = m.mean_abs_error_rad();
        const double elapsed = std::chrono::duration<double>(Clock::now() - t_start).count();
        const double total = epoch_count ? epoch_sum["total"] / epoch_count : NAN;
        log.epochs.push_back({double(pos.epoch), double(meta.global_step), opts[0]->lr(), total,
                              m.mean_abs_error_rad(), m.fraction_max_below(0.2), elapsed});
        RunLog::write_rows(run / "steps.csv", log.step_header, log.steps);
        RunLog::write_rows(run / "log.csv", log.epoch_header, log.epochs);
        write_curve();
        say(str("epoch ", pos.epoch + 1, " done: val mean joint error ", m.mean_abs_error_rad(),
                " rad, max error < 0.2 rad on ", 100 * m.fraction_max_below(0.2), "% of ", m.frames(), " frames"));
        const bool best = m.mean_abs_error_rad() < meta.best_val_error_rad;
        if (best) {
          meta.best_val_error_rad = m.mean_abs_error_rad();
          meta.best_epoch = pos.epoch;
        }
        save(last_path);
        if (best) {  // a copy of last.ckpt, put in place atomically like the checkpoint itself
          const fs::path tmp = best_path.string() + ".partial";
          fs::copy_file(last_path, tmp, fs::copy_options::overwrite_existing);
          fs::rename(tmp, best_path);
        }
      }
      epoch_sum.clear();
      epoch_count = 0;
      ++result.epochs_completed;
    }
    const double minutes = std::chrono::duration<double>(Clock::now() - t_start).count() / 60;
    bool budget = (max_steps > 0 && meta.global_step >= max_steps) ||
                  (loop.max_minutes > 0 && minutes >= loop.max_minutes);
    if (coll) {  // every rank stops at the same step
      double b = budget ? 1 : 0;
      coll->allreduce_sum(&b, 1);
      budget = b > 0;
    }
    const bool done = next.epoch >= loop.epochs;
    if (stop_requested || budget) {
      stop_now = true;
      result.interrupted = stop_requested;
    }
    const bool periodic = loop.checkpoint_every_steps > 0 && meta.global_step % loop.checkpoint_every_steps == 0;
    if (!epoch_end && (stop_now || periodic) && lead) {
      RunLog::write_rows(run / "steps.csv", log.step_header, log.steps);
      save(last_path);
    }
    if (done) result.finished = true;
  }
  if (tty) std::fprintf(out, "\n");
  result.global_step = meta.global_step;
  result.best_val_error_rad = meta.best_val_error_rad;
  if (lead) {
    if (!log.epochs.empty() || !log.steps.empty()) {
      RunLog::write_rows(run / "steps.csv", log.step_header, log.steps);
      write_curve();
    }
    const BatchPosition p = loader.position();
    say(str(result.finished ? "finished" : result.interrupted ? "stopped on request" : "stopped (budget)",
            " after ", meta.global_step, " steps (epoch ", std::min<int64_t>(p.epoch + 1, loop.epochs),
            "); ", meta.best_epoch >= 0 ? str("best val mean joint error ", meta.best_val_error_rad,
                                             " rad (epoch ", meta.best_epoch + 1, ")")
                                         : std::string("no validation yet (it runs at epoch ends)"),
            "\n  run:        ", run.string(), "\n  curves:     ", (run / "loss_curve.png").string(),
            ", ", (run / "log.csv").string(), "\n  checkpoint: ", last_path.string(),
            fs::exists(best_path) ? ", best: " + best_path.string() : std::string(),
            result.finished ? "" : "\n  continue with --resume"));
  }
  return result;
}

}  // namespace transteleop
