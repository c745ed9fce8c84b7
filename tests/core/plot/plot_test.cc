#include "core/plot/plot.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "tests/core/temp_dir.h"

namespace transteleop::plot {
namespace {

// The first series colour (tab10 blue, 31 119 180) as OpenCV reads it (BGR), with tolerance for
// anti-aliasing.
bool is_series_blue(const cv::Vec3b& p) { return p[0] > 140 && p[2] < 90 && p[1] > 80 && p[1] < 150; }
bool is_black(const cv::Vec3b& p) { return p[0] < 40 && p[1] < 40 && p[2] < 40; }
// The frame's one-pixel lines come out grey where they straddle two pixel rows.
bool is_dark(const cv::Vec3b& p) { return p[0] < 128 && p[1] < 128 && p[2] < 128; }

// The plot box's frame: the rows and columns that are mostly black (the frame lines are the only
// long black lines of a figure).
struct Box {
  int top = -1, bottom = -1, left = -1, right = -1;
};
Box find_box(const cv::Mat3b& img) {
  Box b;
  for (int y = 0; y < img.rows; ++y) {
    int dark = 0;
    for (int x = 0; x < img.cols; ++x) dark += is_dark(img(y, x));
    if (dark > img.cols / 2) (b.top < 0 ? b.top : b.bottom) = y;
  }
  for (int x = 0; x < img.cols; ++x) {
    int dark = 0;
    for (int y = 0; y < img.rows; ++y) dark += is_dark(img(y, x));
    if (dark > img.rows / 2) (b.left < 0 ? b.left : b.right) = x;
  }
  return b;
}

// The mean row of the series-coloured pixels in column x.
double series_row(const cv::Mat3b& img, int x) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    if (is_series_blue(img(y, x))) sum += y, ++n;
  return n ? sum / n : -1;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// An independent base64 decoder (RFC 4648) for the round trip.
std::string base64_decode(const std::string& text) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  unsigned bits = 0;
  int count = 0;
  for (const char c : text) {
    if (c == '=') break;
    const size_t v = alphabet.find(c);
    if (v == std::string::npos) return "<bad base64 character>";
    bits = (bits << 6) | unsigned(v);
    count += 6;
    if (count >= 8) {
      count -= 8;
      out += char((bits >> count) & 0xff);
    }
  }
  return out;
}

LinePlot flat_line(double y_value, bool log_y, Range y_range) {
  LinePlot p;
  p.title = "flat line";
  p.x_label = "x (m)";
  p.y_label = "y (m)";
  p.x_range = Range{0, 1};
  p.y_range = y_range;
  p.log_y = log_y;
  p.series = {{"y = const", {0, 0.5, 1}, {y_value, y_value, y_value}, {}, {}}};
  return p;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(PlotTest, LinePlotPngHasTheAskedSize) {
  const TempDir dir;
  const std::string path = (dir / "line.png").string();
  write_line_plot(path, flat_line(0.5, false, {0, 1}), {640, 400});
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 400);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial.png"));
}

TEST(PlotTest, LinePanelsStackAtThePanelSize) {
  const TempDir dir;
  const std::string path = (dir / "panels.png").string();
  write_line_panels(path, {flat_line(0.5, false, {0, 1}), flat_line(0.2, false, {0, 1}),
                           flat_line(0.7, false, {0, 1})},
                    {500, 300});
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 500);
  EXPECT_EQ(img.rows, 900);
}

// A horizontal line at a known y lands at the matching height of the plot box: mid-height for
// 0.5 of [0, 1], three quarters down for 0.25, mid-height for 0.1 of the log range [0.01, 1].
TEST(PlotTest, KnownLineLandsWhereTheAxesSay) {
  const TempDir dir;
  struct Case {
    double y;
    bool log_y;
    Range range;
    double fraction_down;  // from the box's top edge to its bottom edge
  };
  for (const Case& c : {Case{0.5, false, {0, 1}, 0.5}, Case{0.25, false, {0, 1}, 0.75},
                        Case{0.1, true, {0.01, 1}, 0.5}, Case{0.9, false, {0.5, 1}, 0.2}}) {
    const std::string path = (dir / "line.png").string();
    write_line_plot(path, flat_line(c.y, c.log_y, c.range), {800, 500});
    const cv::Mat3b img = cv::imread(path);
    ASSERT_FALSE(img.empty());
    const Box box = find_box(img);
    ASSERT_GT(box.bottom - box.top, 200) << "no plot frame found";
    ASSERT_GT(box.right - box.left, 400) << "no plot frame found";
    const double expected = box.top + c.fraction_down * (box.bottom - box.top);
    for (const double fx : {0.1, 0.5, 0.9}) {
      const int x = int(box.left + fx * (box.right - box.left));
      EXPECT_NEAR(series_row(img, x), expected, 2.0) << "y = " << c.y << " at column " << x;
    }
    // Left of the line's first x (x range starts at 0 = the frame) there is no series colour.
    EXPECT_EQ(series_row(img, box.left - 5), -1);
    // The legend's sample line, in the series' colour, sits above the box.
    int legend_pixels = 0;
    for (int y = 0; y < box.top; ++y)
      for (int x = 0; x < img.cols; ++x) legend_pixels += is_series_blue(img(y, x));
    EXPECT_GT(legend_pixels, 20) << "no legend above the plot box";
  }
}

TEST(PlotTest, BarReachesItsValue) {
  const TempDir dir;
  const std::string path = (dir / "bars.png").string();
  BarPlot p{"bars", "joint", "error (rad)", {"A", "B"},
            {{"run 1", {0.5, 0.25}, {0.4, 0.2}, {0.6, 0.3}}, {"run 2", {0.1, 0.2}, {}, {}}},
            Range{0, 1}};
  write_bar_plot(path, p, {700, 450});
  const cv::Mat3b img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 700);
  EXPECT_EQ(img.rows, 450);
  const Box box = find_box(img);
  ASSERT_GT(box.bottom - box.top, 150);
  // Category A spans the first half of the box; run 1's bar is its left part (0.1 .. 0.46 of
  // the category slot 0 .. 1 in world x -0.5 .. 0.5): its top is at 0.5 of the y range.
  const int x = int(box.left + (0.5 - 0.4 + 0.2) / 2.0 * (box.right - box.left));
  int top = -1;
  for (int y = box.top + 1; y < box.bottom; ++y)
    if (is_series_blue(img(y, x))) {
      top = y;
      break;
    }
  EXPECT_NEAR(top, box.top + 0.5 * (box.bottom - box.top), 2.0);
}

TEST(PlotTest, ImageGridDrawsDepthAsGrey) {
  const TempDir dir;
  const std::string path = (dir / "grid.png").string();
  const int n = 96;
  GridImage top_far{n, n, std::vector<float>(size_t(n * n), -1.0f)};
  for (int i = 0; i < n * n / 2; ++i) top_far.pixels[size_t(i)] = 1.0f;  // top half far = black
  const GridImage near{n, n, std::vector<float>(size_t(n * n), -1.0f)};
  ImageGrid g{"gallery", {"input", "generated"}, {{"frame 1", {top_far, near}}}, 96};
  write_image_grid(path, g);
  const cv::Mat3b img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  const PngSize size = image_grid_size(g);
  EXPECT_EQ(img.cols, size.width_px);
  EXPECT_EQ(img.rows, size.height_px);
  // Rows holding a black run as wide as most of a cell: the far half of the first crop (give or
  // take a row where it meets the frame) and the frame lines; an all-grey or inverted drawing
  // gives none or twice as many.
  int black_rows = 0;
  for (int y = 0; y < img.rows; ++y) {
    int run = 0, best = 0;
    for (int x = 0; x < img.cols; ++x) {
      run = is_black(img(y, x)) ? run + 1 : 0;
      best = std::max(best, run);
    }
    black_rows += best >= n * 9 / 10;
  }
  EXPECT_GE(black_rows, n / 2 - 2);
  EXPECT_LE(black_rows, n / 2 + 4);
}

TEST(PlotTest, BadSeriesGiveErrorsNamingThem) {
  const TempDir dir;
  const std::string path = (dir / "bad.png").string();
  LinePlot p = flat_line(0.5, false, {0, 1});
  p.series.push_back({"empty one", {}, {}, {}, {}});
  EXPECT_NE(error_of([&] { write_line_plot(path, p); }).find("series 'empty one': no points"),
            std::string::npos);
  p.series.back() = {"short y", {0, 1, 2}, {1, 2}, {}, {}};
  const std::string mismatch = error_of([&] { write_line_plot(path, p); });
  EXPECT_NE(mismatch.find("series 'short y'"), std::string::npos) << mismatch;
  EXPECT_NE(mismatch.find("3 x and 2 y"), std::string::npos) << mismatch;
  p.series.back() = {"half band", {0, 1}, {1, 2}, {0, 1}, {}};
  EXPECT_NE(error_of([&] { write_line_plot(path, p); }).find("series 'half band'"), std::string::npos);
  p.series.back() = {"log zero", {0, 1}, {1, 0}, {}, {}};
  p.log_y = true;
  p.y_range.reset();
  EXPECT_NE(error_of([&] { write_line_plot(path, p); }).find("series 'log zero': y[1] = 0"),
            std::string::npos);
  BarPlot b{"bars", "joint", "error (rad)", {"A", "B"}, {{"run 1", {0.5}, {}, {}}}, {}};
  EXPECT_NE(error_of([&] { write_bar_plot(path, b); }).find("group 'run 1'"), std::string::npos);
  b.groups[0] = {"run 2", {0.5, 0.2}, {0.6, 0.1}, {0.7, 0.3}};
  EXPECT_NE(error_of([&] { write_bar_plot(path, b); }).find("group 'run 2': error bar for 'A'"),
            std::string::npos);
  ImageGrid g{"gallery", {"input", "generated"}, {{"frame 1", {GridImage{2, 2, {0, 0, 0}}}}}, 96};
  EXPECT_NE(error_of([&] { write_image_grid(path, g); }).find("row 0 'frame 1'"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(PlotTest, UnwritablePathGivesAnErrorNamingTheFile) {
  const std::string path = "/nonexistent-dir/plot.png";
  const std::string e = error_of([&] { write_line_plot(path, flat_line(0.5, false, {0, 1})); });
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("cannot create"), std::string::npos) << e;
}

// PLplot's state is per stream: the same figure drawn before and after other figures (and a
// failed one) comes out with the same pixels.
TEST(PlotTest, RepeatedCallsInOneProcessAreIndependent) {
  const TempDir dir;
  const std::string a = (dir / "a.png").string(), b = (dir / "b.png").string();
  LinePlot p = flat_line(0.3, false, {0, 1});
  p.series.push_back({"band", {0, 0.5, 1}, {0.6, 0.7, 0.6}, {0.5, 0.6, 0.5}, {0.7, 0.8, 0.7}});
  write_line_plot(a, p, {600, 400});
  write_bar_plot((dir / "bars.png").string(),
                 {"bars", "joint", "error (rad)", {"A"}, {{"r", {1.0}, {}, {}}}, {}});
  EXPECT_THROW(write_line_plot(b, LinePlot{"bad", "x", "y", {}, {}, false, false, "",
                                           {{"empty", {}, {}, {}, {}}}}),
               Error);
  write_line_plot(b, p, {600, 400});
  const cv::Mat3b ia = cv::imread(a), ib = cv::imread(b);
  ASSERT_FALSE(ia.empty());
  ASSERT_EQ(ia.size(), ib.size());
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);
}

TEST(PlotTest, Base64MatchesRfc4648) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64_encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\xff\x00\xfe", 3)), "/wD+");
}

TEST(PlotTest, DataUriDecodesBackToTheFile) {
  const TempDir dir;
  const std::string path = (dir / "line.png").string();
  write_line_plot(path, flat_line(0.5, false, {0, 1}), {300, 200});
  const std::string uri = embed_png_data_uri(path);
  const std::string prefix = "data:image/png;base64,";
  ASSERT_EQ(uri.compare(0, prefix.size(), prefix), 0);
  const std::string bytes = read_bytes(path);
  ASSERT_GT(bytes.size(), 100u);
  EXPECT_EQ(base64_decode(uri.substr(prefix.size())), bytes);

  const std::string text = (dir / "not.png").string();
  std::ofstream(text) << "hello";
  EXPECT_NE(error_of([&] { embed_png_data_uri(text); }).find("not a PNG"), std::string::npos);
  EXPECT_NE(error_of([&] { embed_png_data_uri((dir / "missing.png").string()); }).find("missing.png"),
            std::string::npos);
}

}  // namespace
}  // namespace transteleop::plot
