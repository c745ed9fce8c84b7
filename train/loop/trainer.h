// The training loop: `transteleop train --config CFG --data DIR --out RUN [--resume]`.
//
// RUN holds, refreshed as the run goes:
//   config.yaml        the config the run was started with
//   steps.csv          one row per step: global_step, epoch, step, lr, the loss terms
//   log.csv            one row per epoch: train loss means, validation mean joint error (rad) and
//                      the fraction of frames whose max joint error is below 0.2 rad, time
//   loss_curve.png     the training losses by step and the validation error by epoch
//   last.ckpt          the latest checkpoint (each epoch end, every checkpoint_every_steps, on a
//                      stop); best.ckpt: the one of the epoch with the lowest validation error
// A run stops at the end of its epochs, at max_steps / max_minutes, or on request (Ctrl-C:
// after the current step), always with last.ckpt at the exact position it stopped; --resume
// continues from it bit for bit (same weights as a run that never stopped).
//
// With a Collective (MPI, one process per rank) every rank trains on its slice of each global
// batch (BatchLoader), BatchNorm statistics span the global batch, gradients are summed over the
// ranks and divided by their count before each optimizer step; rank 0 alone validates and writes
// RUN. The result equals a one-process run of the same global batch up to float summation order.
//
// The pieces the loop is made of: run_checkpoints.h (the run directory's checks, resume,
// last.ckpt and best.ckpt), run_log.h (steps.csv, log.csv), run_curve.h (loss_curve.png),
// gradient_average.h (the all-reduce), validation.h, and core/progress.h (the progress line:
// images of the run, rate, ETA, then the step and its losses).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>

#include "nn/collective.h"

namespace transteleop {

struct TrainRunOptions {
  std::string config_path;
  std::string data_dir;
  std::string run_dir;
  bool resume = false;
  int64_t max_steps = -1;       // overrides train.max_steps when >= 0
  int threads = -1;             // overrides train.threads when >= 0
  Collective* collective = nullptr;       // null: one process
  // Set (by a SIGINT handler): stop after this step. The handler must not run on a thread that
  // computes: oneDNN's JIT sgemm moves the stack pointer into the heap, where a signal frame then
  // lands (cli/cmd_train.cc's StopSignals blocks the signals there and takes them on a thread
  // of its own).
  const std::atomic<bool>* stop = nullptr;
  std::FILE* out = stderr;      // progress and messages (rank 0)
};

struct TrainRunResult {
  int64_t global_step = 0;
  int64_t epochs_completed = 0;
  double best_val_error_rad = 0;  // mean absolute joint error of best.ckpt
  double last_val_error_rad = 0;  // of the last validation (NaN when none ran)
  bool finished = false;          // all epochs done (false: stopped by a budget or a request)
  bool interrupted = false;       // stopped by *stop
};

// Runs (or resumes) a training run. Throws Error for bad input: the config (file and key), the
// data directory, an existing run without --resume, a checkpoint of another model, corrupt, or of
// other data; in each case nothing in RUN is overwritten.
TrainRunResult run_training(const TrainRunOptions& options);

}  // namespace transteleop
