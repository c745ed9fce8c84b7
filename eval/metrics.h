// The paper's evaluation (docs/paper_facts.md §5, Fig. 5) of one run's predictions on a split:
//   (a) the fraction of frames whose max absolute joint error is below t, t in 0..0.4 rad, over
//       the paper's 17 joints (J1 of every finger and of the thumb left out, §3) and over all 22;
//   (b) the fraction of frames whose max keypoint error is below t, t in 0..20 mm, the 16
//       keypoints of §4 by forward kinematics of the predicted and of the true joints
//       (eval/keypoints.h), per axis (max over keypoints and x, y, z of |FK(pred) - FK(true)|)
//       and Euclidean (max over keypoints of |FK(pred) - FK(true)|);
//   (c) the mean absolute error per joint and overall (17 and 22 joints), rad and degrees.
// Every scalar is a mean over frames of a per-frame number, so every scalar gets a bootstrap
// percentile interval over test frames (eval/bootstrap.h), and two runs on the same frames get a
// paired interval of their difference.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "eval/bootstrap.h"
#include "train/loop/predict.h"

namespace transteleop {

// One scalar with its bootstrap interval: a row of REPORT/metrics.csv.
struct Metric {
  std::string name;  // stable: "mean_abs_joint_error_17_rad", "auc_max_joint_17", "mae_rad_FFJ3"
  std::string unit;  // "rad", "deg", "mm", "1" (fractions and areas)
  double value = 0;
  double lo = 0, hi = 0;  // percentile interval (BootstrapOptions::confidence)
};

// A cumulative error curve: fraction[i] = the fraction of frames whose error is < threshold[i].
struct Curve {
  // "max_joint_17", "max_joint_22", "max_keypoint_axis", "max_keypoint_euclidean"
  std::string name;
  std::string unit;                 // of the thresholds: "rad" or "mm"
  std::vector<double> threshold;    // (points) ascending, from 0 to the range's end
  std::vector<double> fraction;     // (points) in [0, 1]
  std::vector<double> fraction_lo;  // (points) bootstrap interval of each point
  std::vector<double> fraction_hi;  // (points)
  // The area under the exact step curve over [0, range end], divided by the range:
  // mean over frames of max(0, 1 - error / range end). 1 = every frame's error is 0,
  // 0 = every frame's error is at or beyond the range's end. Also the row "auc_" + name.
  Metric auc;
};

struct MetricsOptions {
  int curve_points = 41;            // thresholds 0, step, ..., range end (step 0.01 rad)
  double joint_range_rad = 0.4;     // curve (a)
  double keypoint_range_mm = 20.0;  // curve (b)
  std::vector<double> joint_fraction_thresholds_rad = {0.1, 0.2, 0.3};  // rows frac_..._below_
  std::string robot = "builtin:shadow_e_right";  // whose forward kinematics (b) uses
  BootstrapOptions bootstrap;
};

// What one frame contributes; every metric is a mean of one of these columns over frames.
struct FrameErrors {
  int64_t frames = 0;
  std::vector<std::string> joint_names;        // (22) "FFJ4" ... "THJ1", docs/paper_facts.md §3
  std::vector<double> abs_joint_error_rad;     // (frames, 22) |pred - true|
  std::vector<double> max_joint_error_17_rad;  // (frames)
  std::vector<double> max_joint_error_22_rad;  // (frames)
  std::vector<double> max_keypoint_axis_error_mm;  // (frames)
  std::vector<double> max_keypoint_error_mm;       // (frames) Euclidean, max over keypoints
  std::vector<double> mean_keypoint_error_mm;      // (frames) Euclidean, mean over keypoints
  std::vector<double> image_error_mm;              // (frames) or empty: no decoder
};

// All of one run's numbers. The figures plot the four curves and the per-joint bars of several
// runs; the report writes `metrics` as REPORT/metrics.csv rows.
struct RunMetrics {
  std::string run;  // the run's label in the report (the caller's; compute_metrics leaves it "")
  std::string checkpoint, model_kind, data_dir, split;
  int64_t global_step = 0;
  int64_t frames = 0;
  Curve max_joint_17, max_joint_22;                 // (a)
  Curve max_keypoint_axis, max_keypoint_euclidean;  // (b)
  // (c): (22) in docs/paper_facts.md §3 order, names "FFJ4" ...; paper_joint[j] is true for the
  // 17 joints of the paper's bars (paper_joint_indices()).
  std::vector<std::string> joint_names;
  std::vector<bool> paper_joint;
  std::vector<Metric> joint_mae_rad;  // (22) rows "mae_rad_<joint>"
  std::vector<Metric> joint_mae_deg;  // (22) rows "mae_deg_<joint>"
  // Every scalar above and the overall ones, in a stable order (see metric_names()).
  std::vector<Metric> metrics;

  // The metric of that name, or nullptr.
  const Metric* find(const std::string& name) const;
};

// The indices (into the 22, §3 order) of the 17 joints of the paper's bars: J1 of FF, LF, MF,
// RF and TH left out.
std::vector<int> paper_joint_indices();

// Checks the predictions (Error naming the field, the expected and the found size, or the frame
// and joint of a non-finite value) and computes every frame's errors.
FrameErrors compute_frame_errors(const SplitPredictions& predictions,
                                 const MetricsOptions& options = {});

// Fills max_joint_error_17_rad and max_joint_error_22_rad from abs_joint_error_rad.
void recompute_max_joint_errors(FrameErrors* errors);

// The curves, bars and scalars of one run, with bootstrap intervals.
RunMetrics summarize_metrics(const FrameErrors& errors, const MetricsOptions& options = {});

// compute_frame_errors + summarize_metrics, with the run's identity copied over.
RunMetrics compute_metrics(const SplitPredictions& predictions, const MetricsOptions& options = {});

// The names of the scalar metrics for these errors, in RunMetrics::metrics order.
std::vector<std::string> metric_names(const FrameErrors& errors,
                                      const MetricsOptions& options = {});

// The per-frame column whose mean over frames is metric `name` (Error for an unknown name).
std::vector<double> metric_column(const FrameErrors& errors, const std::string& name,
                                  const MetricsOptions& options = {});

// a's metric minus b's on the same frames, with a paired bootstrap interval (the same resampled
// frame indices for both). Error when the runs have different frame counts or the metric is
// unknown. The result's name is the metric's, its value mean(a) - mean(b).
Metric paired_difference(const FrameErrors& a, const FrameErrors& b, const std::string& name,
                         const MetricsOptions& options = {});

// REPORT/metrics.csv: header "run,metric,unit,value,lo,hi", one row per run and metric, fields
// quoted as RFC 4180 when they hold a comma or a quote, numbers in shortest round-trip form.
struct MetricRow {
  std::string run;
  Metric metric;
};
std::vector<MetricRow> metric_rows(const std::vector<RunMetrics>& runs);
void write_metrics_csv(const std::string& path, const std::vector<MetricRow>& rows);
// Error naming the file, line and field for a bad header, field count or number.
std::vector<MetricRow> read_metrics_csv(const std::string& path);

// A run's per-frame errors as CSV, for the report cache: summarize_metrics and paired_difference
// need nothing else, so a cached run is rescored and compared without its checkpoint. Header
// "frame,<22 joint names>,max_keypoint_axis_error_mm,max_keypoint_error_mm,
// mean_keypoint_error_mm[,image_error_mm]"; the max joint errors are recomputed on reading.
void write_frame_errors_csv(const std::string& path, const FrameErrors& errors);
FrameErrors read_frame_errors_csv(const std::string& path);

}  // namespace transteleop
