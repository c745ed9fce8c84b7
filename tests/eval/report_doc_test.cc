#include "eval/report_doc.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"
#include "core/plot/plot.h"
#include "eval/evaluation_report.h"
#include "tests/core/error_text.h"
#include "tests/core/temp_dir.h"
#include "tests/dataset/test_pairs.h"
#include "tests/eval/eval_test_support.h"

namespace transteleop {
namespace {

using testing::error_of;

TEST(ReportDocTest, MarkdownAndHtmlComeFromTheSameBlocks) {
  TempDir dir;
  const std::string d = dir.path().string();
  plot::LinePlot lp;
  lp.title = "t";
  lp.x_label = "x (rad)";
  lp.y_label = "y";
  lp.series.push_back({"a", {0, 1}, {0, 1}, {}, {}});
  std::filesystem::create_directories(d + "/figures");
  plot::write_line_plot(d + "/figures/f.png", lp);

  ReportDoc doc("Title <1>");
  doc.heading("Part & parcel");
  doc.paragraph("a **bold** claim on `x*y`");
  doc.table({{"run", "value"}, {"x|y", "1 < 2"}});
  doc.figure("figures/f.png", "the figure");
  doc.pre("line 1\nline 2");
  const std::string md = doc.markdown();
  EXPECT_EQ(md.rfind("# Title <1>\n", 0), 0u);
  EXPECT_NE(md.find("## Part & parcel\n"), std::string::npos);
  EXPECT_NE(md.find("| run | value |\n|---|---|\n| x\\|y | 1 < 2 |\n"), std::string::npos);
  EXPECT_NE(md.find("![the figure](figures/f.png)"), std::string::npos);
  EXPECT_NE(md.find("```\nline 1\nline 2\n```\n"), std::string::npos);

  const std::string html = doc.html(d);
  EXPECT_NE(html.find("<title>Title &lt;1&gt;</title>"), std::string::npos);
  EXPECT_NE(html.find("<h2>Part &amp; parcel</h2>"), std::string::npos);
  EXPECT_NE(html.find("<p>a <b>bold</b> claim on <code>x*y</code></p>"), std::string::npos);
  EXPECT_NE(html.find("<td>1 &lt; 2</td>"), std::string::npos);
  EXPECT_NE(html.find("<img src=\"" + plot::embed_png_data_uri(d + "/figures/f.png") + "\""),
            std::string::npos);
  EXPECT_EQ(html.find("figures/f.png"), std::string::npos);  // self-contained: no file links

  // Figures are read from the report folder: none there, so nothing is written.
  EXPECT_THROW(write_report_doc(d + "/out", doc), Error);
  EXPECT_FALSE(std::filesystem::exists(d + "/out/report.md"));
  write_report_doc(d, doc);
  EXPECT_EQ(testing::read_bytes(d + "/report.md"), md);
  EXPECT_EQ(testing::read_bytes(d + "/report.html"), html);
}

TEST(ReportDocTest, BadTablesAndMissingFiguresAreNamed) {
  ReportDoc doc("t");
  EXPECT_NE(error_of([&] { doc.table({{"run", "value"}, {"only one"}}); })
                .find("row 1 has 1 cells, the header 2"),
            std::string::npos);
  doc.figure("figures/missing.png", "gone");
  EXPECT_NE(error_of([&] { doc.html("/nonexistent"); }).find("missing.png"), std::string::npos);
}

TEST(EvaluationReportTest, SummaryRowsCarryTheMetricsAndTheirIntervals) {
  SplitPredictions p = exact_predictions(40);
  const int j = joint_index_of("FFJ3");
  for (int i = 0; i < 40; ++i) p.predicted[size_t(i * kTestJoints + j)] += 0.17f;
  RunEvaluation r;
  r.label = "offset";
  r.errors = compute_frame_errors(p);
  r.metrics = summarize_metrics(r.errors);
  r.metrics.model_kind = "transteleop";
  const auto rows = summary_table({r});
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][0], "offset");
  EXPECT_EQ(rows[1][3], "40");
  // One joint of 17 off by 0.17 rad on every frame: the mean is 0.01 rad, the interval exact.
  EXPECT_EQ(rows[1][4], "0.0100 [0.0100, 0.0100]");
  EXPECT_EQ(rows[1].back(), "-");  // no image error without images
  const std::string text = format_text_table(rows);
  EXPECT_NE(text.find("offset"), std::string::npos);

  TempDir dir;
  ReportDoc doc("t");
  EvaluationReportOptions o;
  o.out_dir = dir.path().string();
  add_evaluation_section({r}, o, &doc);
  for (const char* f : {"fig5a_max_joint_17", "fig5a_max_joint_22", "fig5b_max_keypoint_axis",
                        "fig5b_max_keypoint_euclidean", "fig5c_joint_mae"})
    EXPECT_TRUE(std::filesystem::exists(o.out_dir + "/figures/" + f + ".png")) << f;
  // A gallery is copied under a file name made safe from the run's label.
  const std::string png = o.out_dir + "/g.png";
  plot::ImageGrid grid;
  grid.title = "g";
  grid.column_titles = {"input"};
  grid.rows.push_back({"frame 0", {plot::GridImage{2, 2, {0.f, 1.f, -1.f, 0.5f}}}});
  plot::write_image_grid(png, grid);
  RunEvaluation named = r;
  named.label = "a/b c";
  named.gallery_png = png;
  add_evaluation_section({named}, o, &doc);
  EXPECT_TRUE(std::filesystem::exists(o.out_dir + "/figures/gallery_a_b_c.png"));

  RunEvaluation fewer = r;
  fewer.label = "fewer";
  fewer.metrics.frames = 39;
  EXPECT_NE(error_of([&] { add_evaluation_section({r, fewer}, o, &doc); }).find("same split"),
            std::string::npos);
}

}  // namespace
}  // namespace transteleop
