#include "core/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace transteleop {

namespace {
constexpr double kTerminalPeriodS = 0.1;  // redraw at most 10 times a second
constexpr double kLogPeriodS = 10.0;      // a log line at most every 10 s (and each 10% only)
constexpr int kBarWidth = 20;
}  // namespace

ProgressBar::ProgressBar(std::string label, int64_t total, std::string unit, FILE* out,
                         ProgressStyle style)
    : label_(std::move(label)), unit_(std::move(unit)), total_(std::max<int64_t>(total, 0)),
      out_(out), style_(style) {
  if (style_ == ProgressStyle::kAuto)
    style_ = (out_ != nullptr && isatty(fileno(out_))) ? ProgressStyle::kTerminal : ProgressStyle::kLog;
  if (out_ == nullptr) style_ = ProgressStyle::kSilent;
  start_ = last_draw_ = Clock::now();
}

ProgressBar::~ProgressBar() { finish(); }

double ProgressBar::elapsed_s() const {
  return std::chrono::duration<double>(Clock::now() - start_).count();
}

std::string ProgressBar::format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  char text[32];
  std::snprintf(text, sizeof(text), "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return text;
}

void ProgressBar::start_at(int64_t done) {
  TT_CHECK(done_ == start_done_ && !finished_, "start_at() after advance()");
  done_ = start_done_ = done;
  last_decile_ = total_ > 0 ? int(std::clamp<int64_t>(done_ * 10 / total_, 0, 10)) : 0;
}

void ProgressBar::set_status(std::string status) { status_ = std::move(status); }

void ProgressBar::set_log_every(int64_t n) { log_every_ = n; }

void ProgressBar::advance(int64_t n) {
  TT_CHECK(!finished_, "advance() after finish()");
  done_ += n;
  if (style_ == ProgressStyle::kSilent) return;
  const auto now = Clock::now();
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  if (style_ == ProgressStyle::kTerminal) {
    if (since_draw >= kTerminalPeriodS) draw(false);
    return;
  }
  if (log_every_ > 0) {
    if (done_ / log_every_ != (done_ - n) / log_every_) draw(false);
    return;
  }
  const int decile = total_ > 0 ? int(std::min<int64_t>(10, done_ * 10 / total_)) : 0;
  if (decile > last_decile_ && decile < 10 && since_draw >= kLogPeriodS) {
    last_decile_ = decile;
    draw(false);
  }
}

void ProgressBar::show() {
  if (style_ != ProgressStyle::kSilent && !finished_ && done_ != drawn_done_) draw(false);
}

void ProgressBar::message(const std::string& text) {
  if (style_ == ProgressStyle::kSilent) return;
  if (line_open_) std::fprintf(out_, "\n");
  line_open_ = false;
  std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
}

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  if (style_ != ProgressStyle::kSilent) draw(true);
}

void ProgressBar::draw(bool final_line) {
  last_draw_ = Clock::now();
  const double elapsed = elapsed_s();
  const int64_t work = done_ - start_done_;  // this bar's share, which the rate is of
  const double rate = elapsed > 0 ? double(work) / elapsed : 0.0;
  const double fraction = total_ > 0 ? std::min(1.0, double(done_) / double(total_)) : 1.0;
  std::string line;
  if (final_line) {
    line = str(label_, ": ", work, " ", unit_, " in ", format_duration(elapsed), " (",
               std::lround(rate), " ", unit_, "/s)");
  } else {
    const int filled = int(fraction * kBarWidth);
    const double eta = rate > 0 ? double(total_ - done_) / rate : NAN;
    line = str(label_, " [", std::string(filled, '#'), std::string(kBarWidth - filled, '.'), "] ",
               done_, "/", total_, " ", std::lround(100 * fraction), "%  ", std::lround(rate), " ",
               unit_, "/s  ETA ", format_duration(eta));
    if (!status_.empty()) line += "  " + status_;
  }
  if (style_ == ProgressStyle::kTerminal) {
    // \r + clear to the end of the line (ESC [ K), newline only after the last draw.
    std::fprintf(out_, "\r%s\x1b[K%s", line.c_str(), final_line ? "\n" : "");
    line_open_ = !final_line;
  } else {
    std::fprintf(out_, "%s\n", line.c_str());
  }
  std::fflush(out_);
  drawn_done_ = done_;
  ++lines_;
}

}  // namespace transteleop
