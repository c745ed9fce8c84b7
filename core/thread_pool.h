// A fixed pool of worker threads for data-parallel loops. The calling thread takes part, so a
// pool of n threads spawns n - 1 workers. Work is split statically (thread t always gets the same
// range for the same n), which keeps per-thread partial sums, and so results, deterministic.
// No allocation per call: the loop body is passed by pointer, not wrapped in std::function.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace transteleop {

class ThreadPool {
 public:
  explicit ThreadPool(int num_threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return num_threads_; }

  // Calls fn(thread) once on each of the num_threads() threads; returns when all are done.
  template <typename F>
  void run_on_all(F&& fn) {
    if (num_threads_ == 1) {
      fn(0);
      return;
    }
    run_impl(&trampoline<std::remove_reference_t<F>>, &fn);
  }

  // Splits [0, n) into num_threads() contiguous ranges; calls fn(begin, end, thread) for each
  // non-empty one. Ranges below min_chunk items are merged so tiny loops stay on one thread.
  template <typename F>
  void parallel_for(int64_t n, F&& fn, int64_t min_chunk = 1) {
    int64_t parts = num_threads_;
    if (min_chunk > 1) parts = std::max<int64_t>(1, std::min<int64_t>(parts, n / min_chunk));
    if (parts <= 1 || n <= 1) {
      if (n > 0) fn(int64_t{0}, n, 0);
      return;
    }
    run_on_all([&](int t) {
      if (t >= parts) return;
      const int64_t b = n * t / parts, e = n * (t + 1) / parts;
      if (b < e) fn(b, e, t);
    });
  }

 private:
  template <typename F>
  static void trampoline(void* f, int thread) {
    (*static_cast<F*>(f))(thread);
  }
  void run_impl(void (*call)(void*, int), void* fn);
  void worker(int thread);

  int num_threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_cv_, done_cv_;
  uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  void (*call_)(void*, int) = nullptr;
  void* fn_ = nullptr;
};

}  // namespace transteleop
