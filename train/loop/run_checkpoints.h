// The checkpoints of a run directory: last.ckpt, the exact position a run stopped at (written at
// each epoch end, every checkpoint_every_steps and on a stop), and best.ckpt, a copy of the
// last.ckpt of the epoch with the lowest validation error. Both are put in place atomically.
#pragma once

#include <filesystem>
#include <string>

#include "core/rng.h"
#include "train/data/batch_loader.h"
#include "train/loop/checkpoint.h"
#include "train/model/model.h"

namespace transteleop {

class RunCheckpoints {
 public:
  // Throws Error, before anything is written, when `run_dir` already holds a run and `resume`
  // is false, or holds none and `resume` is true.
  RunCheckpoints(const std::string& run_dir, bool resume);

  const std::filesystem::path& last_path() const { return last_; }
  const std::filesystem::path& best_path() const { return best_; }
  bool has_best() const { return std::filesystem::exists(best_); }

  // --resume: loads last.ckpt into `model` and `rng` and returns its metadata, after checking
  // that it was trained on the data of fingerprint `data_fingerprint` (in `data_dir`). Throws
  // Error naming the file, with `model` and `rng` unchanged, when it is another model, corrupt,
  // or of other data.
  CheckpointMeta resume(Model* model, Rng* rng, const std::string& data_fingerprint,
                        const std::string& data_dir) const;

  // Writes last.ckpt: `model` with `meta`, whose random generator state and position are set
  // from `rng` and `position` first.
  void save_last(CheckpointMeta* meta, Model& model, const Rng& rng, BatchPosition position) const;

  // At the end of `epoch`, validated at `val_error_rad`: records a new best in `meta`, writes
  // last.ckpt (save_last) and, for a new best, copies it to best.ckpt.
  void save_epoch_end(CheckpointMeta* meta, Model& model, const Rng& rng, BatchPosition position,
                      int64_t epoch, double val_error_rad) const;

 private:
  std::filesystem::path last_, best_;
};

}  // namespace transteleop
