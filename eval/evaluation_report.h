// The comparison of several runs scored on the same split: the paper's Fig. 5 (a), (b), (c) for
// all of them, the gallery of each run with a decoder, the summary table with 95% intervals,
// and REPORT/metrics.csv. `transteleop evaluate --runs ...` writes it as the whole report; the
// ablation (eval/ablation.h) appends its claims and sections.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "eval/report_doc.h"
#include "eval/run_evaluation.h"

namespace transteleop {

struct EvaluationReportOptions {
  std::string out_dir;        // figures go to out_dir/figures/
  std::string figure_prefix;  // prepended to figure names (two splits in one report)
  std::string heading = "Results";
  MetricsOptions metrics;
};

// Writes the figures and appends the section to *doc: summary table, figures, per-joint table.
void add_evaluation_section(const std::vector<RunEvaluation>& runs,
                            const EvaluationReportOptions& options, ReportDoc* doc);

// The summary: one row per run (name, model, step, frames, then the headline metrics as
// "value [lo, hi]"), header first. Shared by the report and the terminal.
std::vector<std::vector<std::string>> summary_table(const std::vector<RunEvaluation>& runs);

// The table as aligned text columns, for the terminal.
std::string format_text_table(const std::vector<std::vector<std::string>>& rows);

// "0.0934 [0.0921, 0.0948]" with `digits` significant decimals.
std::string format_metric(const Metric& m, int decimals = 4);

}  // namespace transteleop
