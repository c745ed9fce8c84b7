// A progress bar for long work (generation, import, inspection, training) on stderr, with rate
// and ETA.
//
// On a terminal it redraws one line in place, at most 10 times a second:
//   generate [##########..........]  1024/2000  51%  512 pairs/s  ETA 0:00:02
// Anywhere else (a log file, CI, a Slurm job) it prints a plain line only when the work crosses
// another 10% and at least 10 s after the previous line (or, with set_log_every(n), each time
// the count crosses a multiple of n), plus the final line, so a log of a long run holds a
// handful of lines, not thousands.
//
// A status text (set_status: the training loss, say) follows the ETA on every progress line.
// The rate and the ETA count only the work done since the bar was made: work done before (a
// resumed run, start_at) counts towards the bar and the percentage, not towards the rate.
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
  // Prints the final line (the count, elapsed time and mean rate of this bar's work). Idempotent.
  void finish();

  // Work already done when the bar starts (before the first advance()).
  void start_at(int64_t done);
  // Text printed after the ETA on the following progress lines ("" for none).
  void set_status(std::string status);
  // kLog only: a line each time the count crosses a multiple of n, instead of each 10% at
  // least 10 s apart (n <= 0: the 10% rule).
  void set_log_every(int64_t n);
  // Prints the current progress line now (on a terminal, in place), unless the last line
  // printed already shows this count.
  void show();
  // Prints `text` on a line of its own. On a terminal the bar's line stays as it was and the
  // bar continues on the next line.
  void message(const std::string& text);

  int64_t done() const { return done_; }
  double elapsed_s() const;
  int lines_printed() const { return lines_; }

  // "0:01:05" for 65 s; "--:--" for a non-finite or negative value.
  static std::string format_duration(double seconds);

 private:
  void draw(bool final_line);

  using Clock = std::chrono::steady_clock;
  std::string label_, unit_, status_;
  int64_t total_ = 0, done_ = 0;
  int64_t start_done_ = 0;  // done_ when the bar started (start_at): not in the rate
  int64_t log_every_ = 0;
  int64_t drawn_done_ = -1;  // done_ on the last line printed
  FILE* out_ = nullptr;
  ProgressStyle style_ = ProgressStyle::kLog;
  Clock::time_point start_, last_draw_;
  int last_decile_ = 0;
  int lines_ = 0;
  bool line_open_ = false;  // kTerminal: a progress line without its newline yet
  bool finished_ = false;
};

}  // namespace transteleop
