#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "eval/metrics.h"
#include "tests/eval/eval_test_support.h"

namespace transteleop {
namespace {

std::string temp_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "tt_eval_tests";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void write_file(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no Error)";
}

// Every value reads back as the same double; a run name with a comma and a quote survives.
TEST(MetricsCsvTest, RowsRoundTripExactly) {
  const std::vector<MetricRow> rows = {
      {"run \"a\", seed 1", {"auc_max_joint_17", "1", 0.1 + 0.2, 1.0 / 3, 2.0 / 3}},
      {"b", {"mae_rad_FFJ3", "rad", 1e-300, -0.0, 12345.678901234567}}};
  const std::string path = temp_path("metrics.csv");
  write_metrics_csv(path, rows);
  const std::vector<MetricRow> back = read_metrics_csv(path);
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].run, rows[i].run);
    EXPECT_EQ(back[i].metric.name, rows[i].metric.name);
    EXPECT_EQ(back[i].metric.unit, rows[i].metric.unit);
    EXPECT_EQ(back[i].metric.value, rows[i].metric.value);
    EXPECT_EQ(back[i].metric.lo, rows[i].metric.lo);
    EXPECT_EQ(back[i].metric.hi, rows[i].metric.hi);
  }
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "run,metric,unit,value,lo,hi");
}

TEST(MetricsCsvTest, RunMetricsGiveOneRowPerRunAndMetric) {
  RunMetrics a = compute_metrics(exact_predictions(3)), b = a;
  a.run = "first";
  b.run = "second";
  const std::vector<MetricRow> rows = metric_rows({a, b});
  ASSERT_EQ(rows.size(), 2 * a.metrics.size());
  EXPECT_EQ(rows.front().run, "first");
  EXPECT_EQ(rows.back().run, "second");
  EXPECT_EQ(rows.back().metric.name, a.metrics.back().name);
}

TEST(MetricsCsvTest, MalformedFilesNameLineAndField) {
  const std::string path = temp_path("bad.csv");
  write_file(path, "run,metric,value\n");
  EXPECT_NE(error_of([&] { read_metrics_csv(path); }).find("line 1"), std::string::npos);
  write_file(path, "run,metric,unit,value,lo,hi\nr,m,rad,0.5,0.4,0.6\nr,m,rad,abc,0.4,0.6\n");
  const std::string e = error_of([&] { read_metrics_csv(path); });
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  EXPECT_NE(e.find("'value'"), std::string::npos) << e;
  write_file(path, "run,metric,unit,value,lo,hi\nr,m,rad,0.5,0.4\n");
  EXPECT_NE(error_of([&] { read_metrics_csv(path); }).find("5 fields"), std::string::npos);
  write_file(path, "run,metric,unit,value,lo,hi\n\"r,m,rad,0.5,0.4,0.6\n");
  EXPECT_NE(error_of([&] { read_metrics_csv(path); }).find("quoted"), std::string::npos);
  EXPECT_THROW(read_metrics_csv(temp_path("does_not_exist.csv")), Error);
}

// The cache: per-frame errors read back give the same metrics, intervals included.
TEST(MetricsCsvTest, FrameErrorsRoundTripToTheSameMetrics) {
  SplitPredictions p = exact_predictions(30);
  for (size_t i = 0; i < p.predicted.size(); ++i) p.predicted[i] += 0.003f * float(i % 17);
  p.image_error_mm.assign(30, 0.0);
  for (int i = 0; i < 30; ++i) p.image_error_mm[size_t(i)] = 2.0 + 0.1 * (i % 5);
  const FrameErrors e = compute_frame_errors(p);
  const std::string path = temp_path("frames.csv");
  write_frame_errors_csv(path, e);
  const FrameErrors back = read_frame_errors_csv(path);
  EXPECT_EQ(back.frames, e.frames);
  EXPECT_EQ(back.joint_names, e.joint_names);
  EXPECT_EQ(back.abs_joint_error_rad, e.abs_joint_error_rad);
  EXPECT_EQ(back.max_joint_error_17_rad, e.max_joint_error_17_rad);
  EXPECT_EQ(back.max_keypoint_error_mm, e.max_keypoint_error_mm);
  EXPECT_EQ(back.image_error_mm, e.image_error_mm);
  const RunMetrics a = summarize_metrics(e), b = summarize_metrics(back);
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (size_t m = 0; m < a.metrics.size(); ++m) {
    EXPECT_EQ(a.metrics[m].value, b.metrics[m].value) << a.metrics[m].name;
    EXPECT_EQ(a.metrics[m].lo, b.metrics[m].lo) << a.metrics[m].name;
  }
  write_file(path, "frame,FFJ4\n0,0.1\n");
  EXPECT_NE(error_of([&] { read_frame_errors_csv(path); }).find("columns"), std::string::npos);
}

}  // namespace
}  // namespace transteleop
