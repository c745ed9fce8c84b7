#include "core/thread_pool.h"

#include "core/error.h"

namespace transteleop {

ThreadPool::ThreadPool(int num_threads) : num_threads_(num_threads) {
  TT_CHECK(num_threads >= 1, "thread pool needs at least one thread, got ", num_threads);
  for (int t = 1; t < num_threads; ++t) workers_.emplace_back([this, t] { worker(t); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::run_impl(void (*call)(void*, int), void* fn) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    call_ = call;
    fn_ = fn;
    pending_ = num_threads_ - 1;
    ++generation_;
  }
  start_cv_.notify_all();
  call(fn, 0);
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [this] { return pending_ == 0; });
}

void ThreadPool::worker(int thread) {
  uint64_t seen = 0;
  for (;;) {
    void (*call)(void*, int);
    void* fn;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      call = call_;
      fn = fn_;
    }
    call(fn, thread);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_cv_.notify_one();
    }
  }
}

}  // namespace transteleop
