// The CSV logs of a run directory (train/loop/trainer.h):
//   steps.csv  one row per step: global_step, epoch, step, lr, then one column per loss term
//   log.csv    one row per epoch: epoch, global_step, lr, train_total (the epoch's mean total
//              loss), val_mean_error_rad, val_frac_max_below_0.2rad, elapsed_s
// Both are kept in memory (they are small) and rewritten whole, so that a resume drops the rows
// of the steps it redoes. Values are written with 9 significant digits.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace transteleop {

struct EpochLogRow {
  int64_t epoch = 0;        // 0-based
  int64_t global_step = 0;  // steps done at the epoch's end
  double lr = 0;
  double train_total = 0;  // mean total loss over the epoch's steps
  double val_mean_error_rad = 0;
  double val_frac_max_below_02rad = 0;
  double elapsed_s = 0;  // since this process started the run
};

class RunLog {
 public:
  // Empty logs with the standard headers.
  RunLog();
  // The logs in `run_dir` as of a checkpoint taken after `global_step` steps, at the start (or
  // inside) of epoch `epoch`: rows of later steps and of epochs from `epoch` on are dropped.
  static RunLog resume(const std::filesystem::path& run_dir, int64_t global_step, int64_t epoch);

  // Appends a step's row. `names[i]` is the loss term of `values[i]`; a name not seen before
  // adds a column (NaN in the earlier rows), a column without a value here gets NaN.
  void add_step(int64_t global_step, int64_t epoch, int64_t step, double lr,
                const std::vector<std::string>& names, const std::vector<double>& values);
  void add_epoch(const EpochLogRow& row);

  // The mean of the loss term `name` over the logged steps of `epoch` (NaN: none logged).
  double epoch_mean(int64_t epoch, const std::string& name) const;

  // steps.csv and log.csv in `run_dir`, each written to .partial and renamed into place. Throw
  // Error naming the file when a write fails.
  void write_steps(const std::filesystem::path& run_dir) const;
  void write_epochs(const std::filesystem::path& run_dir) const;

  bool empty() const { return steps_.empty() && epochs_.empty(); }
  // The loss term columns of steps.csv start here.
  static constexpr size_t kFirstTermColumn = 4;
  const std::vector<std::string>& step_header() const { return step_header_; }
  const std::vector<std::vector<double>>& steps() const { return steps_; }
  // Rows of log.csv, in EpochLogRow's field order.
  const std::vector<std::vector<double>>& epochs() const { return epochs_; }

 private:
  std::vector<std::string> step_header_, epoch_header_;
  std::vector<std::vector<double>> steps_, epochs_;
};

}  // namespace transteleop
