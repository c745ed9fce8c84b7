// transteleop ablate --config configs/ablation/demo.yaml --out DIR: the paper's comparison as one
// resumable job (eval/ablation.h; docs/evaluation.md).
#include <cstdio>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/stop_signals.h"
#include "core/error.h"
#include "eval/ablation.h"

namespace transteleop {

int run_ablate_command(int argc, char** argv) {
  ArgParser p("transteleop ablate",
              "Generate the datasets of an ablation config, train each of its runs on the same\n"
              "shards for the same epochs with the same seed, score them on the same test split\n"
              "(and on the generalisation sets), and write DIR/report/ with the paper's claims\n"
              "judged. Rerunning the command skips finished runs and resumes an unfinished one;\n"
              "Ctrl-C stops after the current step with a checkpoint.");
  p.option("config", "YAML", "ablation config", "configs/ablation/demo.yaml");
  p.option("out", "DIR", "output directory (data/, configs/, runs/, report/)");
  p.option("threads", "N", "threads (overrides the config's; 0 = all cores)");
  p.epilog(
      "Examples:\n"
      "  transteleop ablate --config configs/ablation/demo.yaml --out out/ablation/demo\n"
      "  transteleop ablate --config configs/ablation/paper.yaml --out /shared/ablation\n");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("out")) throw Error("--out DIR is required (the ablation's output directory)");
  AblateOptions o;
  o.config_path = p.get("config");
  o.out_dir = p.get("out");
  if (p.has("threads")) o.threads = p.get_int("threads");
  o.stop = &g_stop;
  const StopSignals stop_signals;
  const AblateResult r = run_ablation(o);
  return r.finished ? 0 : 130;
}

}  // namespace transteleop
