// Ctrl-C for the long commands (train, ablate): the first SIGINT or SIGTERM asks the work to
// stop after the current step (with a checkpoint), the second ends the process.
#pragma once

#include <pthread.h>

#include <atomic>
#include <csignal>
#include <thread>

namespace transteleop {

inline std::atomic<bool> g_stop{false};

// First Ctrl-C: stop after the current step, with a checkpoint. Second: the default (exit now).
extern "C" inline void on_sigint(int) {
  g_stop.store(true);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

// oneDNN's JIT sgemm points the stack pointer into a heap buffer while it runs (oneDNN issue
// 4845): a signal handled on such a thread pushes its frame into the heap, and the process later
// aborts in free() ("corrupted size vs. prev_size") or crashes. So SIGINT and SIGTERM are blocked
// in this thread before any compute thread starts (threads inherit the mask), and a watcher
// thread takes them with sigwait. Threads that libraries started before this (OpenBLAS's, TBB's)
// never run oneDNN code; if the kernel hands them the signal, on_sigint runs on their own stack.
class StopSignals {
 public:
  StopSignals() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set_, &old_mask_);
    std::signal(SIGINT, on_sigint);
    std::signal(SIGTERM, on_sigint);
    watcher_ = std::thread([this] {
      for (;;) {
        int sig = 0;
        if (sigwait(&set_, &sig) != 0 || done_.load()) return;
        if (!g_stop.load()) {  // the first signal (whichever thread took it)
          on_sigint(sig);
          continue;
        }
        // A second signal: its default action (the process ends now).
        std::signal(sig, SIG_DFL);
        pthread_sigmask(SIG_UNBLOCK, &set_, nullptr);
        raise(sig);
      }
    });
  }
  ~StopSignals() {
    done_.store(true);
    pthread_kill(watcher_.native_handle(), SIGTERM);  // wakes its sigwait
    watcher_.join();
    pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  sigset_t set_, old_mask_;
  std::atomic<bool> done_{false};
  std::thread watcher_;
};


}  // namespace transteleop
