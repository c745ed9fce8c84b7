// transteleop evaluate --runs RUN... --data DIR [--split test] --out REPORT: scores trained runs
// on a dataset split with the paper's metrics and writes the comparison report
// (eval/evaluation_report.h; docs/evaluation.md).
#include <cstdio>
#include <filesystem>

#include "cli/args.h"
#include "cli/commands.h"
#include "core/error.h"
#include "eval/evaluation_report.h"

namespace transteleop {

int run_evaluate_command(int argc, char** argv) {
  ArgParser p("transteleop evaluate",
              "Score trained runs on a dataset split with the paper's metrics (docs/evaluation.md):\n"
              "the max-joint-error and max-keypoint-error curves with their areas, the per-joint\n"
              "errors, the robot image error, each with a 95% bootstrap interval. Writes\n"
              "REPORT/metrics.csv, REPORT/report.md and a self-contained REPORT/report.html, and\n"
              "prints the summary. Each run's scores are cached in REPORT/cache by checkpoint and\n"
              "data digest: adding a run to a report evaluates only that run.");
  p.multi("runs", "RUN...", "run directories (their best.ckpt) or checkpoint files");
  p.multi("names", "NAME...", "the runs' names in the report (default: the run directories' names)");
  p.option("data", "DIR", "dataset directory (synthetic shards or imported BigHand recordings)");
  p.option("split", "train|val|test", "which shards to score", "test");
  p.option("out", "REPORT", "report directory");
  p.option("checkpoint", "NAME", "which checkpoint of a run directory", "best.ckpt");
  p.option("gallery", "N", "test frames in each run's image gallery", "4");
  p.option("threads", "N", "threads (0 = all cores)", "0");
  p.option("title", "TEXT", "the report's title", "Evaluation");
  p.flag("no-cache", "evaluate every run again (the cache is still refreshed)");
  p.epilog(
      "Example:\n"
      "  transteleop evaluate --runs out/demo/run --data out/dataset/demo --out out/demo/report\n"
      "  transteleop evaluate --runs runs/compact runs/nostn runs/teachnet --data D --out REPORT\n");
  if (!p.parse(argc, argv)) return p.exit_code();
  if (!p.has("runs")) throw Error("--runs RUN... is required (run directories or checkpoints)");
  if (!p.has("data")) throw Error("--data DIR is required");
  if (!p.has("out")) throw Error("--out REPORT is required (the report directory)");
  const std::vector<std::string> runs = p.all("runs");
  const std::vector<std::string> names = p.all("names");
  if (!names.empty() && names.size() != runs.size())
    throw Error(str("--names gives ", names.size(), " names for ", runs.size(), " runs"));
  const std::string out = p.get("out");
  std::filesystem::create_directories(out);

  std::vector<RunEvaluation> evaluated;
  for (size_t i = 0; i < runs.size(); ++i) {
    RunEvaluationOptions o;
    o.run = runs[i];
    if (!names.empty()) o.label = names[i];
    o.checkpoint_name = p.get("checkpoint");
    o.data_dir = p.get("data");
    o.split = p.get("split");
    o.cache_dir = out + "/cache";
    o.threads = p.get_int("threads");
    o.gallery_frames = p.get_int("gallery");
    o.read_cache = !p.flag_set("no-cache");
    evaluated.push_back(evaluate_run(o));
    for (size_t k = 0; k < i; ++k)
      if (evaluated[k].label == evaluated.back().label)
        throw Error(str("two runs are named '", evaluated[k].label, "' (", runs[k], ", ", runs[i],
                        "): give --names"));
  }

  std::vector<RunMetrics> metrics;
  for (const RunEvaluation& r : evaluated) metrics.push_back(r.metrics);
  write_metrics_csv(out + "/metrics.csv", metric_rows(metrics));
  ReportDoc doc(p.get("title"));
  EvaluationReportOptions ro;
  ro.out_dir = out;
  add_evaluation_section(evaluated, ro, &doc);
  write_report_doc(out, doc);
  std::printf("%s", format_text_table(summary_table(evaluated)).c_str());
  std::printf("report: %s/report.html (and report.md, metrics.csv)\n", out.c_str());
  return 0;
}

}  // namespace transteleop
