// transteleop train --config CFG --data DIR --out RUN [--resume]: trains a model on dataset
// shards (train/loop/trainer.h). Under mpirun each process is one rank of a data-parallel run.
#include <pthread.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <thread>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "train/loop/mpi_collective.h"
#include "train/loop/trainer.h"

namespace transteleop {

namespace {

std::atomic<bool> g_stop{false};

// First Ctrl-C: stop after the current step, with a checkpoint. Second: the default (exit now).
extern "C" void on_sigint(int) {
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

}  // namespace

int run_train_command(int argc, char** argv) {
  ArgParser p("transteleop train",
              "Train a model (Transteleop, its variants or a baseline; configs/train/*.yaml) on\n"
              "dataset shards. RUN gets config.yaml, steps.csv, log.csv, loss_curve.png, last.ckpt\n"
              "and best.ckpt. Ctrl-C stops after the current step with a checkpoint; --resume\n"
              "continues exactly from it. Under mpirun, every process is one rank of a\n"
              "data-parallel run (the global batch is split across the ranks).");
  p.option("config", "YAML", "training config", "configs/train/transteleop_compact.yaml");
  p.option("data", "DIR", "dataset directory (transteleop dataset generate --out)");
  p.option("out", "RUN", "run directory");
  p.flag("resume", "continue the run in RUN from RUN/last.ckpt");
  p.option("max-steps", "N", "stop after N steps in all, with a checkpoint (overrides train.max_steps)");
  p.option("threads", "N", "threads per process (overrides train.threads; 0 = all cores)");
  p.epilog(
      "Examples:\n"
      "  transteleop train --data out/demo/dataset --out out/demo/run\n"
      "  transteleop train --data out/demo/dataset --out out/demo/run --resume\n"
      "  mpirun -np 2 transteleop train --config configs/train/transteleop_compact.yaml \\\n"
      "      --data /shared/dataset --out /shared/runs/compact\n");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("data")) throw Error("--data DIR is required (a directory of dataset shards)");
  if (!p.has("out")) throw Error("--out RUN is required (the run directory)");

  TrainRunOptions o;
  o.config_path = p.get("config");
  o.data_dir = p.get("data");
  o.run_dir = p.get("out");
  o.resume = p.flag_set("resume");
  if (p.has("max-steps")) o.max_steps = p.get_int("max-steps");
  if (p.has("threads")) o.threads = p.get_int("threads");
  o.stop = &g_stop;
  const StopSignals stop_signals;

  if (!launched_by_mpi()) {
    const TrainRunResult r = run_training(o);
    return r.interrupted ? 130 : 0;
  }
  MpiCollective mpi;
  o.collective = &mpi;
  try {
    const TrainRunResult r = run_training(o);
    return r.interrupted ? 130 : 0;
  } catch (const std::exception& e) {
    // One rank failing would leave the others waiting in a collective: end them all.
    std::fprintf(stderr, "transteleop train (rank %d of %d): error: %s\n", mpi.rank(), mpi.size(), e.what());
    mpi.abort_all_ranks(1);
  }
}

}  // namespace transteleop
