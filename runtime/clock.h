// The time a runtime loop runs on, injectable so a test can drive the loop tick by tick: now()
// and sleep_until() in seconds on one monotonic time line. The real clock is the steady clock;
// the manual one moves only when told to (or when someone sleeps until a later time).
#pragma once

#include <chrono>

namespace transteleop {

class Clock {
 public:
  virtual ~Clock() = default;
  // Seconds on this clock's monotonic time line (its origin is the clock's own).
  virtual double now() = 0;
  // Returns at once when t_s is not in the future.
  virtual void sleep_until(double t_s) = 0;
};

// std::chrono::steady_clock, seconds since this object was made.
class SteadyClock : public Clock {
 public:
  SteadyClock() : origin_(std::chrono::steady_clock::now()) {}
  double now() override;
  void sleep_until(double t_s) override;

 private:
  std::chrono::steady_clock::time_point origin_;
};

// Time stands still until set() or advance(); sleep_until(t) jumps to t when t is later, so a
// loop that sleeps to its next tick runs through simulated time at once.
class ManualClock : public Clock {
 public:
  explicit ManualClock(double start_s = 0.0) : now_s_(start_s) {}
  double now() override { return now_s_; }
  void sleep_until(double t_s) override {
    if (t_s > now_s_) now_s_ = t_s;
  }
  void set(double t_s) { now_s_ = t_s; }
  void advance(double dt_s) { now_s_ += dt_s; }

 private:
  double now_s_;
};

}  // namespace transteleop
