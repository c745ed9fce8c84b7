// The one way the project draws figures: line plots (curves with optional bands), grouped bar
// plots with error bars and grids of depth crops, each written as a PNG through PLplot's cairo
// driver (pngcairo). Every figure carries a title, axis labels (with units) and a legend (above
// the plot box, so it never hides data); the first eight series get eight distinct colours
// (further series repeat them, dashed). Text is 14 px high at every figure size.
//
// Not thread-safe: PLplot keeps its streams in process-wide state. Each call opens its own plot
// stream, draws one figure and ends that stream, so calls one after another in one process are
// independent, but two threads must not plot at the same time.
//
// Inputs are checked before PLplot sees them; bad input throws Error naming the figure (its title),
// the series, group, row or cell, what was expected and what was found.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace transteleop::plot {

// The PNG's size in pixels.
struct PngSize {
  int width_px = 900;
  int height_px = 540;
};

// An axis interval, min < max (on a log axis both > 0).
struct Range {
  double min = 0, max = 1;
};

struct LineSeries {
  std::string label;             // the legend entry
  std::vector<double> x, y;      // same length, at least one point; x finite, y finite or NaN
                                 // (a NaN y leaves a gap in the line)
  std::vector<double> lower;     // optional band drawn under the line (e.g. a 95% interval):
  std::vector<double> upper;     // both empty or both the length of x, lower <= upper
};

struct LinePlot {
  std::string title;
  std::string x_label;  // with the unit, e.g. "threshold (rad)"
  std::string y_label;  // e.g. "fraction of frames below threshold"
  std::optional<Range> x_range, y_range;  // unset: the data's extent (y padded by 5%)
  bool log_y = false;      // log10 y axis: every y (and band value) must be > 0
  bool integer_x = false;  // x ticks on whole numbers only (steps, epochs)
  std::string note;        // optional text inside the plot box, e.g. "no data yet"
  std::vector<LineSeries> series;  // may be empty (axes and note only)
};

// One group of bars: one bar per category, with its error bar [lo, hi] (the interval's ends, not
// offsets; lo <= value <= hi). lo and hi are both empty (no error bars) or one per category.
struct BarGroup {
  std::string label;  // the legend entry, e.g. the run's name
  std::vector<double> value, lo, hi;
};

// Grouped bars: for each category the groups' bars side by side (the paper's Fig. 5 (c): mean
// absolute error per joint, one group per run).
struct BarPlot {
  std::string title;
  std::string x_label;  // e.g. "joint"
  std::string y_label;  // with the unit, e.g. "mean absolute error (rad)"
  std::vector<std::string> categories;  // at least one
  std::vector<BarGroup> groups;         // at least one, each with one value per category
  std::optional<Range> y_range;         // unset: from min(0, lowest) to the highest bar end + 5%
};

// A grey image, row-major, values in [-1, 1] (the crops' normalised depth: near -1, far and
// background +1). Drawn near = white, far = black; values outside [-1, 1] are drawn as the end
// colour, NaN is an error.
struct GridImage {
  int rows = 0, cols = 0;
  std::vector<float> pixels;  // (rows, cols)
};

struct ImageGridRow {
  std::string label;                // written left of the row, e.g. "test frame 17"
  std::vector<GridImage> images;    // one per column
};

// Rows x columns of depth crops with column titles and row labels (the paper's Fig. 2, right:
// human input / STN-warped input / generated robot image / ground-truth robot image).
struct ImageGrid {
  std::string title;
  std::vector<std::string> column_titles;  // at least one
  std::vector<ImageGridRow> rows;          // at least one, each with one image per column
  int cell_px = 192;                       // each crop is drawn cell_px x cell_px
};

// The PNG size write_image_grid produces for `grid`: the cells (each column as wide as its title
// if that is wider than cell_px) plus the title, row-label and key margins.
PngSize image_grid_size(const ImageGrid& grid);

// The tick positions over [min, max]: the multiples of a round step (1, 2, 2.5 or 5 times a power
// of ten) that fall in the range, about 4-8 of them; with `integer` only whole numbers.
std::vector<double> axis_ticks(double min, double max, bool integer);

// Each writes `path` (PNG; written to a temporary name beside it, then renamed, so a reader never
// sees half a file). Throws Error naming the file when it cannot be written, and the figure's part
// when the input is bad (see above).
void write_line_plot(const std::string& path, const LinePlot& plot, PngSize size = {});
// Several line plots stacked top to bottom in one PNG, each panel `panel_size`, so the PNG is
// panel_size.width_px x (panel_size.height_px * panels.size()). At least one panel.
void write_line_panels(const std::string& path, const std::vector<LinePlot>& panels,
                       PngSize panel_size = {});
void write_bar_plot(const std::string& path, const BarPlot& plot, PngSize size = {});
void write_image_grid(const std::string& path, const ImageGrid& grid);

// Standard base64 (RFC 4648, with '=' padding) of `bytes`.
std::string base64_encode(std::string_view bytes);

// "data:image/png;base64,..." of the PNG at `path`, for an <img src> in a self-contained HTML
// report. Throws Error naming the file when it cannot be read or is not a PNG.
std::string embed_png_data_uri(const std::string& path);

}  // namespace transteleop::plot
