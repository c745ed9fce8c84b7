// transteleop evaluate --checkpoint CKPT --data DIR [--split test]: scores a trained model's
// joint predictions on a dataset split (train/loop/evaluate.h).
#include <cstdio>
#include <fstream>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "train/loop/evaluate.h"

namespace transteleop {

int run_evaluate_command(int argc, char** argv) {
  ArgParser p("transteleop evaluate",
              "Score a checkpoint's joint predictions on a dataset split: mean absolute joint error,\n"
              "per-joint errors, and the fraction of frames whose max joint error is below\n"
              "0.1 / 0.2 / 0.3 rad. The model is rebuilt from the config stored in the checkpoint.");
  p.option("checkpoint", "CKPT", "a checkpoint (RUN/best.ckpt or RUN/last.ckpt)");
  p.option("data", "DIR", "dataset directory");
  p.option("split", "train|val|test", "which shards to score", "test");
  p.option("threads", "N", "threads (0 = all cores)", "0");
  p.option("csv", "FILE", "also write the per-joint errors as CSV");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("checkpoint")) throw Error("--checkpoint CKPT is required");
  if (!p.has("data")) throw Error("--data DIR is required");
  EvaluateOptions o;
  o.checkpoint = p.get("checkpoint");
  o.data_dir = p.get("data");
  o.split = p.get("split");
  o.threads = p.get_int("threads");
  const EvaluateResult r = evaluate_checkpoint(o);
  std::printf("%s", format_evaluation(r).c_str());
  if (p.has("csv")) {
    std::ofstream csv(p.get("csv"));
    csv << "joint,mean_abs_error_rad\n";
    for (size_t j = 0; j < r.joint_names.size(); ++j) csv << r.joint_names[j] << "," << r.joint_mean_abs_error_rad[j] << "\n";
    csv << "all," << r.mean_abs_error_rad << "\n";
    if (!csv) throw Error(str("--csv '", p.get("csv"), "': cannot write"));
  }
  return 0;
}

}  // namespace transteleop
