// A progress bar for long work (generation, import, inspection) on stderr, with rate and ETA.
//
// On a terminal it redraws one line in place, at most 10 times a second:
//   generate [##########..........]  1024/2000  51%  512 pairs/s  ETA 0:00:02
// Anywhere else (a log file, CI, a Slurm job) it prints a plain line only when the work crosses
// another 10% and at least 10 s after the previous line, plus the final line, so a log of a
// long run holds a handful of lines, not thousands.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace transteleop {

enum class ProgressStyle { kAuto, kTerminal, kLog, kSilent };

class ProgressBar {
 public:
  // kAuto: kTerminal when `out` is a TTY, else kLog. `unit` names what is counted ("pairs").
  ProgressBar(std::string label, int64_t total, std::string unit, FILE* out = stderr,
              ProgressStyle style = ProgressStyle::kAuto);
  ~ProgressBar();  // finish() if not done yet
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // Not thread-safe: call from one thread (the generator's writer thread does).
  void advance(int64_t n = 1);
  // Prints the final line (total, elapsed, mean rate). Idempotent.
  void finish();

  int64_t done() const { return done_; }
  double elapsed_s() const;
  int lines_printed() const { return lines_; }

  // "0:01:05" for 65 s; "--:--" for a non-finite or negative value.
  static std::string format_duration(double seconds);

 private:
  void draw(bool final_line);

  using Clock = std::chrono::steady_clock;
  std::string label_, unit_;
  int64_t total_ = 0, done_ = 0;
  FILE* out_ = nullptr;
  ProgressStyle style_ = ProgressStyle::kLog;
  Clock::time_point start_, last_draw_;
  int last_decile_ = 0;
  int lines_ = 0;
  bool finished_ = false;
};

}  // namespace transteleop
