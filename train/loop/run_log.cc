#include "train/loop/run_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/error.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

constexpr const char* kStepsFile = "steps.csv";
constexpr const char* kEpochsFile = "log.csv";

// The rows of a CSV file of numbers; `header` is replaced by the file's header when it has one.
// Rows with another number of cells than the header (a line cut off by a crash) are dropped.
std::vector<std::vector<double>> read_rows(const fs::path& path, std::vector<std::string>* header) {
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

void write_rows(const fs::path& path, const std::vector<std::string>& header,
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

}  // namespace

RunLog::RunLog()
    : step_header_{"global_step", "epoch", "step", "lr"},
      epoch_header_{"epoch",       "global_step",        "lr",
                    "train_total", "val_mean_error_rad", "val_frac_max_below_0.2rad",
                    "elapsed_s"} {}

RunLog RunLog::resume(const fs::path& run_dir, int64_t global_step, int64_t epoch) {
  RunLog log;
  const RunLog fresh;
  log.steps_ = read_rows(run_dir / kStepsFile, &log.step_header_);
  log.epochs_ = read_rows(run_dir / kEpochsFile, &log.epoch_header_);
  if (log.step_header_.empty()) log.step_header_ = fresh.step_header_;
  if (log.epoch_header_.empty()) log.epoch_header_ = fresh.epoch_header_;
  std::erase_if(log.steps_, [&](auto& r) { return r.empty() || r[0] > double(global_step); });
  std::erase_if(log.epochs_, [&](auto& r) { return r.empty() || r[0] >= double(epoch); });
  return log;
}

void RunLog::add_step(int64_t global_step, int64_t epoch, int64_t step, double lr,
                      const std::vector<std::string>& names, const std::vector<double>& values) {
  std::vector<double> row{double(global_step), double(epoch), double(step), lr};
  const size_t columns_before = step_header_.size();
  row.resize(columns_before, NAN);
  for (size_t i = 0; i < names.size(); ++i) {
    auto it = std::find(step_header_.begin(), step_header_.end(), names[i]);
    const size_t c = size_t(it - step_header_.begin());
    if (it == step_header_.end()) step_header_.push_back(names[i]);
    if (row.size() <= c) row.resize(c + 1, NAN);
    row[c] = values[i];
  }
  if (step_header_.size() != columns_before)
    for (auto& r : steps_) r.resize(step_header_.size(), NAN);
  row.resize(step_header_.size(), NAN);
  steps_.push_back(std::move(row));
}

void RunLog::add_epoch(const EpochLogRow& r) {
  epochs_.push_back({double(r.epoch), double(r.global_step), r.lr, r.train_total,
                     r.val_mean_error_rad, r.val_frac_max_below_02rad, r.elapsed_s});
}

double RunLog::epoch_mean(int64_t epoch, const std::string& name) const {
  const auto it = std::find(step_header_.begin(), step_header_.end(), name);
  const size_t c = size_t(it - step_header_.begin());
  double sum = 0;  // in step order, so that a resumed run sums the same numbers the same way
  int64_t count = 0;
  for (auto& r : steps_)
    if (int64_t(r[1]) == epoch) {
      if (it != step_header_.end()) sum += r[c];
      ++count;
    }
  return count ? sum / double(count) : NAN;
}

void RunLog::write_steps(const fs::path& run_dir) const {
  write_rows(run_dir / kStepsFile, step_header_, steps_);
}

void RunLog::write_epochs(const fs::path& run_dir) const {
  write_rows(run_dir / kEpochsFile, epoch_header_, epochs_);
}

}  // namespace transteleop
