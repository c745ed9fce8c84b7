// transteleop train --config CFG --data DIR --out RUN [--resume]: trains a model on dataset
// shards (train/loop/trainer.h). Under mpirun each process is one rank of a data-parallel run.
#include <cstdio>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/stop_signals.h"
#include "core/error.h"
#include "train/loop/mpi_collective.h"
#include "train/loop/trainer.h"

namespace transteleop {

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
