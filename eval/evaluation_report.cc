#include "eval/evaluation_report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "core/plot/plot.h"

namespace transteleop {

namespace fs = std::filesystem;

namespace {

// The headline metrics of the summary, in column order: (metric name, column title, decimals).
struct Column {
  const char* metric;
  const char* title;
  int decimals;
};
constexpr Column kSummary[] = {
    {"mean_abs_joint_error_17_rad", "mean abs joint error, 17 joints (rad)", 4},
    {"mean_abs_joint_error_17_deg", "(deg)", 2},
    {"auc_max_joint_17", "AUC (a), 17 joints", 3},
    {"frac_max_joint_17_below_0_2_rad", "frames max error < 0.2 rad (17)", 3},
    {"auc_max_keypoint_euclidean", "AUC (b), Euclidean", 3},
    {"mean_keypoint_error_mm", "mean keypoint error (mm)", 2},
    {"image_error_mm", "robot image error (mm)", 2},
};

plot::LineSeries curve_series(const std::string& label, const Curve& c) {
  plot::LineSeries s;
  s.label = label;
  s.x = c.threshold;
  s.y = c.fraction;
  s.lower = c.fraction_lo;
  s.upper = c.fraction_hi;
  return s;
}

}  // namespace

std::string format_metric(const Metric& m, int decimals) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.*f [%.*f, %.*f]", decimals, m.value, decimals, m.lo, decimals,
                m.hi);
  return buf;
}

std::vector<std::vector<std::string>> summary_table(const std::vector<RunEvaluation>& runs) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header = {"run", "model", "step", "frames"};
  for (const Column& c : kSummary) header.push_back(c.title);
  rows.push_back(header);
  for (const RunEvaluation& r : runs) {
    std::vector<std::string> row = {r.label, r.metrics.model_kind,
                                    std::to_string(r.metrics.global_step),
                                    std::to_string(r.metrics.frames)};
    for (const Column& c : kSummary) {
      const Metric* m = r.metrics.find(c.metric);
      row.push_back(m ? format_metric(*m, c.decimals) : "-");
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::string format_text_table(const std::vector<std::vector<std::string>>& rows) {
  std::vector<size_t> width;
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) {
      if (width.size() <= c) width.push_back(0);
      width[c] = std::max(width[c], row[c].size());
    }
  std::string s;
  for (const auto& row : rows) {
    for (size_t c = 0; c < row.size(); ++c) {
      s += row[c];
      if (c + 1 < row.size()) s += std::string(width[c] - row[c].size() + 2, ' ');
    }
    s += "\n";
  }
  return s;
}

void add_evaluation_section(const std::vector<RunEvaluation>& runs,
                            const EvaluationReportOptions& o, ReportDoc* doc) {
  if (runs.empty()) throw Error("evaluation report: no runs");
  const std::string fig_dir = o.out_dir + "/figures";
  fs::create_directories(fig_dir);
  const RunEvaluation& first = runs.front();
  for (const RunEvaluation& r : runs)
    if (r.metrics.frames != first.metrics.frames)
      throw Error(str("evaluation report: run '", r.label, "' was scored on ", r.metrics.frames,
                      " frames, run '", first.label, "' on ", first.metrics.frames,
                      ": runs of one report must be scored on the same split"));

  doc->heading(o.heading, 2);
  doc->paragraph(str("Data: `", first.metrics.data_dir, "`, split `", first.metrics.split, "`, ",
                     first.metrics.frames,
                     " frames. Every number is the value on these frames with its 95% bootstrap "
                     "interval over frames in brackets (docs/evaluation.md)."));
  doc->table(summary_table(runs));

  auto line_figure = [&](const std::string& name, const std::string& title, const std::string& x_label,
                         const Curve RunMetrics::*curve, const std::string& caption) {
    plot::LinePlot lp;
    lp.title = title;
    lp.x_label = x_label;
    lp.y_label = "fraction of frames below threshold";
    lp.y_range = plot::Range{0, 1};
    for (const RunEvaluation& r : runs) lp.series.push_back(curve_series(r.label, r.metrics.*curve));
    const std::string file = "figures/" + o.figure_prefix + name + ".png";
    plot::write_line_plot(o.out_dir + "/" + file, lp);
    doc->figure(file, caption);
  };
  line_figure("fig5a_max_joint_17", "(a) max joint error, 17 joints", "threshold (rad)",
              &RunMetrics::max_joint_17,
              "Fig. 5 (a): fraction of frames whose largest absolute joint error over the paper's "
              "17 joints is below the threshold (bands: 95% intervals).");
  line_figure("fig5a_max_joint_22", "(a) max joint error, all 22 joints", "threshold (rad)",
              &RunMetrics::max_joint_22, "Fig. 5 (a) over all 22 joints.");
  line_figure("fig5b_max_keypoint_axis", "(b) max keypoint error, per axis", "threshold (mm)",
              &RunMetrics::max_keypoint_axis,
              "Fig. 5 (b), the release's form: largest |FK(predicted) - FK(true)| over the 16 "
              "keypoints and their x, y, z.");
  line_figure("fig5b_max_keypoint_euclidean", "(b) max keypoint error, Euclidean", "threshold (mm)",
              &RunMetrics::max_keypoint_euclidean,
              "Fig. 5 (b), Euclidean: largest keypoint distance over the 16 keypoints.");

  // (c): the 17 bars with their intervals.
  plot::BarPlot bp;
  bp.title = "(c) mean absolute error per joint";
  bp.x_label = "joint";
  bp.y_label = "mean absolute error (rad)";
  const std::vector<int> paper = paper_joint_indices();
  for (int j : paper) bp.categories.push_back(first.metrics.joint_names[size_t(j)]);
  for (const RunEvaluation& r : runs) {
    plot::BarGroup g;
    g.label = r.label;
    for (int j : paper) {
      const Metric& m = r.metrics.joint_mae_rad[size_t(j)];
      g.value.push_back(m.value);
      g.lo.push_back(m.lo);
      g.hi.push_back(m.hi);
    }
    bp.groups.push_back(std::move(g));
  }
  const std::string bar_file = "figures/" + o.figure_prefix + "fig5c_joint_mae.png";
  plot::write_bar_plot(o.out_dir + "/" + bar_file, bp, plot::PngSize{1100, 540});
  doc->figure(bar_file,
              "Fig. 5 (c): mean absolute error of each of the paper's 17 joints (error bars: 95% "
              "intervals).");

  // Per-joint table (all 22, rad).
  std::vector<std::vector<std::string>> joints = {{"joint"}};
  for (const RunEvaluation& r : runs) joints[0].push_back(r.label + " (rad)");
  for (size_t j = 0; j < first.metrics.joint_names.size(); ++j) {
    std::vector<std::string> row = {first.metrics.joint_names[j] +
                                    (first.metrics.paper_joint[j] ? "" : " (not in the 17)")};
    for (const RunEvaluation& r : runs) row.push_back(format_metric(r.metrics.joint_mae_rad[j], 4));
    joints.push_back(std::move(row));
  }
  doc->heading("Per joint", 3);
  doc->table(std::move(joints));

  bool any_gallery = false;
  for (const RunEvaluation& r : runs) {
    if (r.gallery_png.empty()) continue;
    if (!any_gallery) doc->heading("Generated images", 3);
    any_gallery = true;
    // The label may hold any character (--names): the file name keeps the safe ones.
    std::string stem = r.label;
    for (char& ch : stem)
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_') ch = '_';
    const std::string file = "figures/" + o.figure_prefix + "gallery_" + stem + ".png";
    fs::copy_file(r.gallery_png, o.out_dir + "/" + file, fs::copy_options::overwrite_existing);
    doc->figure(file, r.label +
                          ": human input, STN-warped input (models with the STN), generated robot "
                          "image and ground-truth robot image (near = white).");
  }
}

}  // namespace transteleop
