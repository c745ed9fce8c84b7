#include "core/plot/plot.h"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "core/error.h"

namespace transteleop::plot {

namespace {

// cmap0: 0 the background, 1 axes and text, 2.. the series colours, then their translucent
// band fills. The eight colours are matplotlib's "tab10" without its olive and cyan.
constexpr int kBackground = 0, kInk = 1, kGrid = 2, kFirstSeries = 3;
constexpr int kSeriesColours[][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},
                                     {214, 39, 40},  {148, 103, 189}, {140, 86, 75},
                                     {227, 119, 194}, {127, 127, 127}};
constexpr int kColourCount = int(std::size(kSeriesColours));
constexpr int kFirstBand = kFirstSeries + kColourCount;
constexpr double kBandAlpha = 0.22;
// The PNG's resolution as PLplot is told it, and the text height: fixed in pixels, so text reads
// the same at every figure size (PLplot's default scales it with the page).
constexpr double kDpi = 72, kTextHeightPx = 14;
void set_text_height() { plschr(kTextHeightPx / kDpi * 25.4, 1.0); }

int series_colour(size_t k) { return kFirstSeries + int(k % kColourCount); }
int band_colour(size_t k) { return kFirstBand + int(k % kColourCount); }
// Series past the eighth repeat the colours with a dashed line (PLplot line style 2).
int series_style(size_t k) { return k < size_t(kColourCount) ? 1 : 2; }

// The messages PLplot reports through plabort() during one figure (it draws on regardless).
std::string& plplot_complaints() {
  static std::string complaints;
  return complaints;
}
void collect_complaint(const char* message) {
  plplot_complaints() += message;
  plplot_complaints() += "; ";
}

// One figure = one PLplot stream writing a PNG through pngcairo to a temporary file beside
// `path`; finish() ends the stream and renames the file into place. The destructor ends an
// unfinished stream (an exception while drawing) and removes its file.
class Figure {
 public:
  Figure(const std::string& path, PngSize size) : path_(path), tmp_(path + ".partial.png") {
    if (size.width_px < 16 || size.height_px < 16 || size.width_px > 16384 || size.height_px > 16384)
      throw Error(str("plot '", path, "': the PNG size must be 16..16384 px a side, found ",
                      size.width_px, " x ", size.height_px));
    // PLplot exits the process when it cannot open its output file: open it here first.
    if (!std::ofstream(tmp_, std::ios::binary))
      throw Error(str("plot '", path, "': cannot create '", tmp_,
                      "' (does the directory exist and is it writable?)"));
    plgstrm(&previous_stream_);
    plmkstrm(&stream_);
    plsstrm(stream_);
    plplot_complaints().clear();
    plsabort(collect_complaint);
    plsdev("pngcairo");
    plsfnam(tmp_.c_str());
    plspage(kDpi, kDpi, size.width_px, size.height_px, 0, 0);
    plscmap0n(kFirstBand + kColourCount);
    plscol0(kBackground, 255, 255, 255);
    plscol0(kInk, 0, 0, 0);
    plscol0(kGrid, 221, 221, 221);
    for (int k = 0; k < kColourCount; ++k) {
      const int* c = kSeriesColours[k];
      plscol0(kFirstSeries + k, c[0], c[1], c[2]);
      plscol0a(kFirstBand + k, c[0], c[1], c[2], kBandAlpha);
    }
    plinit();
    open_ = true;
    plfontld(1);
    plcol0(kInk);
  }
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;
  ~Figure() {
    if (!open_) return;
    end_stream();
    std::error_code ignored;
    std::filesystem::remove(tmp_, ignored);
  }

  void finish() {
    end_stream();
    if (!plplot_complaints().empty())
      throw Error(str("plot '", path_, "': PLplot reported: ", plplot_complaints()));
    std::error_code ec;
    if (std::filesystem::file_size(tmp_, ec) == 0 || ec)
      throw Error(str("plot '", path_, "': PLplot wrote no PNG to '", tmp_, "'"));
    std::filesystem::rename(tmp_, path_, ec);
    if (ec) throw Error(str("plot '", path_, "': cannot rename '", tmp_, "' to it: ", ec.message()));
  }

 private:
  void end_stream() {
    plsstrm(stream_);
    plend1();
    plsstrm(previous_stream_);
    plsabort(nullptr);
    open_ = false;
  }

  std::string path_, tmp_;
  PLINT stream_ = 0, previous_stream_ = 0;
  bool open_ = false;
};

std::string figure_name(const std::string& kind, const std::string& title) {
  return str(kind, " '", title, "'");
}

// ---- input checks ------------------------------------------------------------------------

void check_range(const std::string& figure, const char* axis, const std::optional<Range>& r,
                 bool log) {
  if (!r) return;
  if (!std::isfinite(r->min) || !std::isfinite(r->max) || !(r->min < r->max))
    throw Error(str(figure, ": the ", axis, " range must be finite with min < max, found [",
                    r->min, ", ", r->max, "]"));
  if (log && !(r->min > 0))
    throw Error(str(figure, ": the log ", axis, " range must be > 0, found [", r->min, ", ",
                    r->max, "]"));
}

void check_series(const std::string& figure, const LineSeries& s, bool log_y) {
  const std::string name = str(figure, ": series '", s.label, "'");
  if (s.x.empty()) throw Error(str(name, ": no points (expected at least one x, y pair)"));
  if (s.x.size() != s.y.size())
    throw Error(str(name, ": x and y must have the same length, found ", s.x.size(), " x and ",
                    s.y.size(), " y"));
  if (s.lower.size() != s.upper.size() || (!s.lower.empty() && s.lower.size() != s.x.size()))
    throw Error(str(name, ": the band needs lower and upper both empty or both of length ",
                    s.x.size(), ", found ", s.lower.size(), " lower and ", s.upper.size(),
                    " upper"));
  for (size_t i = 0; i < s.x.size(); ++i) {
    if (!std::isfinite(s.x[i])) throw Error(str(name, ": x[", i, "] = ", s.x[i], " is not finite"));
    if (std::isinf(s.y[i])) throw Error(str(name, ": y[", i, "] = ", s.y[i], " (expected finite or NaN)"));
    if (log_y && !(s.y[i] > 0) && !std::isnan(s.y[i]))
      throw Error(str(name, ": y[", i, "] = ", s.y[i], " on a log axis (expected > 0)"));
    if (s.lower.empty()) continue;
    const double lo = s.lower[i], hi = s.upper[i];
    if (std::isnan(lo) != std::isnan(hi) || std::isinf(lo) || std::isinf(hi) || lo > hi)
      throw Error(str(name, ": band [", i, "] = [", lo, ", ", hi,
                      "] (expected finite lower <= upper, or both NaN)"));
    if (log_y && !std::isnan(lo) && !(lo > 0))
      throw Error(str(name, ": lower[", i, "] = ", lo, " on a log axis (expected > 0)"));
  }
}

void check_bar_plot(const BarPlot& p) {
  const std::string figure = figure_name("bar plot", p.title);
  if (p.categories.empty()) throw Error(str(figure, ": no categories (expected at least one)"));
  if (p.groups.empty()) throw Error(str(figure, ": no groups (expected at least one)"));
  check_range(figure, "y", p.y_range, false);
  const size_t n = p.categories.size();
  for (const BarGroup& g : p.groups) {
    const std::string name = str(figure, ": group '", g.label, "'");
    if (g.value.size() != n)
      throw Error(str(name, ": expected one value per category (", n, "), found ", g.value.size()));
    if (g.lo.size() != g.hi.size() || (!g.lo.empty() && g.lo.size() != n))
      throw Error(str(name, ": error bars need lo and hi both empty or both of length ", n,
                      ", found ", g.lo.size(), " lo and ", g.hi.size(), " hi"));
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(g.value[i]))
        throw Error(str(name, ": value for '", p.categories[i], "' = ", g.value[i], " is not finite"));
      if (!g.lo.empty() && !(g.lo[i] <= g.value[i] && g.value[i] <= g.hi[i] &&
                             std::isfinite(g.lo[i]) && std::isfinite(g.hi[i])))
        throw Error(str(name, ": error bar for '", p.categories[i], "' = [", g.lo[i], ", ",
                        g.hi[i], "] does not hold the value ", g.value[i],
                        " (expected finite lo <= value <= hi)"));
    }
  }
}

void check_image_grid(const ImageGrid& g) {
  const std::string figure = figure_name("image grid", g.title);
  if (g.column_titles.empty()) throw Error(str(figure, ": no columns (expected at least one title)"));
  if (g.rows.empty()) throw Error(str(figure, ": no rows (expected at least one)"));
  if (g.cell_px < 8 || g.cell_px > 2048)
    throw Error(str(figure, ": cell_px must be 8..2048, found ", g.cell_px));
  for (size_t r = 0; r < g.rows.size(); ++r) {
    const ImageGridRow& row = g.rows[r];
    const std::string name = str(figure, ": row ", r, " '", row.label, "'");
    if (row.images.size() != g.column_titles.size())
      throw Error(str(name, ": expected one image per column (", g.column_titles.size(),
                      "), found ", row.images.size()));
    for (size_t c = 0; c < row.images.size(); ++c) {
      const GridImage& im = row.images[c];
      const std::string cell = str(name, ", column '", g.column_titles[c], "'");
      if (im.rows <= 0 || im.cols <= 0 || im.pixels.size() != size_t(im.rows) * size_t(im.cols))
        throw Error(str(cell, ": expected rows x cols pixels with rows, cols > 0, found ", im.rows,
                        " x ", im.cols, " and ", im.pixels.size(), " pixels"));
      for (size_t i = 0; i < im.pixels.size(); ++i)
        if (std::isnan(im.pixels[i]))
          throw Error(str(cell, ": pixel (", i / size_t(im.cols), ", ", i % size_t(im.cols),
                          ") is NaN (expected a value in [-1, 1])"));
    }
  }
}

// ---- layout ------------------------------------------------------------------------------

// The current page (subpage) in mm and the character height in mm.
struct Page {
  double width_mm, height_mm, char_mm;
};
Page current_page() {
  PLFLT x0, x1, y0, y1, def, ht;
  plgspa(&x0, &x1, &y0, &y1);
  plgchr(&def, &ht);
  return {x1 - x0, y1 - y0, ht};
}

// A rough width of `text` in characters' heights (PLplot has no public text-extent query).
double text_width_chars(const std::string& text) { return 0.7 * double(text.size()); }

// The legend's layout: as many columns as fit the box width, then rows.
struct LegendLayout {
  int rows = 0, columns = 0;
};
LegendLayout legend_layout(const std::vector<std::string>& labels, double box_width_chars) {
  if (labels.empty()) return {};
  double widest = 0;
  for (const std::string& s : labels) widest = std::max(widest, text_width_chars(s));
  const double column = widest + 5.5;  // the sample line, the gaps
  const int n = int(labels.size());
  const int columns = std::clamp(int(box_width_chars / column), 1, std::min(n, 4));
  return {(n + columns - 1) / columns, columns};
}
constexpr double kLegendRowChars = 1.8;

// Sets the plot box (viewport) in mm from margins in character heights, leaving `legend_rows`
// rows for the legend between the title and the box; returns the box width in characters.
double set_box(const Page& page, double left, double right, double bottom, int legend_rows) {
  const double top = 2.6 + kLegendRowChars * legend_rows + (legend_rows ? 0.8 : 0);
  const double c = page.char_mm;
  plsvpa(left * c, page.width_mm - right * c, bottom * c, page.height_mm - top * c);
  return (page.width_mm - (left + right) * c) / c;
}

// The title above the legend, and the legend (outside the box, above it).
void draw_title_and_legend(const std::string& title, const std::vector<std::string>& labels,
                           LegendLayout layout, bool colour_boxes,
                           const std::vector<int>& styles) {
  plcol0(kInk);
  plmtex("t", 1.2 + kLegendRowChars * layout.rows + (layout.rows ? 0.8 : 0), 0.5, 0.5,
         title.c_str());
  if (labels.empty()) return;
  const int n = int(labels.size());
  std::vector<PLINT> opts(n, colour_boxes ? PL_LEGEND_COLOR_BOX : PL_LEGEND_LINE);
  std::vector<PLINT> colours(n), text_colours(n, kInk), patterns(n, 0), line_styles(n);
  std::vector<PLFLT> scales(n, 0.8), box_widths(n, 1.0), line_widths(n, 2.0);
  std::vector<const char*> text(n);
  for (int k = 0; k < n; ++k) {
    colours[k] = series_colour(size_t(k));
    line_styles[k] = styles.empty() ? 1 : styles[size_t(k)];
    text[k] = labels[size_t(k)].c_str();
  }
  PLFLT width, height;
  pllegend(&width, &height, PL_LEGEND_ROW_MAJOR, PL_POSITION_OUTSIDE | PL_POSITION_TOP, 0.0, 0.01,
           0.05, kBackground, kInk, 1, layout.rows, layout.columns, n, opts.data(), 0.8, 1.0,
           kLegendRowChars, 0.0, text_colours.data(), text.data(), colours.data(), patterns.data(),
           scales.data(), box_widths.data(), colours.data(), line_styles.data(), line_widths.data(),
           nullptr, nullptr, nullptr, nullptr);
}

// The tick step PLplot's plbox gets for [min, max] (0: let PLplot choose).
double tick_step(double min, double max, bool integer) {
  const std::vector<double> t = axis_ticks(min, max, integer);
  return t.size() >= 2 ? t[1] - t[0] : 0.0;
}

// The decimals that write every multiple of `step` exactly (0.025: 3), so PLplot's labels do not
// round 0.025 to "0.03"; 0 for PLplot's own choice.
int label_decimals(double step) {
  if (!(step > 0)) return 0;
  for (int d = 0; d <= 9; ++d) {
    const double scaled = step * std::pow(10.0, d);
    if (std::abs(scaled - std::round(scaled)) < 1e-6 * scaled) return d;
  }
  return 9;
}

// The frame with labelled ticks: x and y each with the label precision of its step.
void draw_frame(const char* xopt, double xstep, PLINT xsub, const char* yopt, double ystep) {
  plcol0(kInk);
  const int dx = label_decimals(xstep), dy = label_decimals(ystep);
  plprec(xstep > 0, dx);
  plbox(xopt, xstep, xsub, "", 0, 0);
  plprec(ystep > 0, dy);
  plbox("", 0, 0, yopt, ystep, 0);
  plprec(0, 0);
}

// ---- line plots --------------------------------------------------------------------------

struct Extent {
  double min = INFINITY, max = -INFINITY;
  void add(double v) {
    if (std::isfinite(v)) min = std::min(min, v), max = std::max(max, v);
  }
  bool empty() const { return !(max >= min); }
};

// Spans [i, j) of consecutive indices where every value of `ok` holds.
template <typename Ok>
std::vector<std::pair<size_t, size_t>> runs(size_t n, Ok ok) {
  std::vector<std::pair<size_t, size_t>> out;
  for (size_t i = 0; i < n;) {
    if (!ok(i)) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < n && ok(j)) ++j;
    out.emplace_back(i, j);
    i = j;
  }
  return out;
}

void draw_line_plot(const LinePlot& p) {
  const std::string figure = figure_name("line plot", p.title);
  check_range(figure, "x", p.x_range, false);
  check_range(figure, "y", p.y_range, p.log_y);
  for (const LineSeries& s : p.series) check_series(figure, s, p.log_y);

  // 1. The axis ranges: given, or the data's extent (log y: whole decades around it).
  auto ty = [&](double y) { return p.log_y ? std::log10(y) : y; };
  Extent ex, ey;
  for (const LineSeries& s : p.series)
    for (size_t i = 0; i < s.x.size(); ++i) {
      ex.add(s.x[i]);
      ey.add(ty(s.y[i]));
      if (!s.lower.empty()) ey.add(ty(s.lower[i])), ey.add(ty(s.upper[i]));
    }
  double x0 = 0, x1 = 1, y0 = p.log_y ? -1 : 0, y1 = p.log_y ? 0 : 1;
  if (p.x_range) {
    x0 = p.x_range->min, x1 = p.x_range->max;
  } else if (!ex.empty()) {
    x0 = ex.min, x1 = ex.max > ex.min ? ex.max : ex.min + 1;
  }
  if (p.y_range) {
    y0 = ty(p.y_range->min), y1 = ty(p.y_range->max);
  } else if (!ey.empty() && p.log_y) {
    y0 = std::floor(ey.min), y1 = std::max(std::ceil(ey.max), y0 + 1);
  } else if (!ey.empty()) {
    const double pad = ey.max > ey.min ? 0.05 * (ey.max - ey.min) : 0.5;
    y0 = ey.min - pad, y1 = ey.max + pad;
  }

  // 2. The box, the title and the legend above it.
  pladv(0);
  set_text_height();
  const Page page = current_page();
  std::vector<std::string> labels;
  std::vector<int> styles;
  for (size_t k = 0; k < p.series.size(); ++k)
    labels.push_back(p.series[k].label), styles.push_back(series_style(k));
  const double box_chars = (page.width_mm / page.char_mm) - 10.5;
  const LegendLayout layout = legend_layout(labels, box_chars);
  set_box(page, 8.5, 2.0, 4.2, layout.rows);
  plwind(x0, x1, y0, y1);

  // 3. The grid, the bands (under every line), the lines, then the frame on top.
  const double xstep = tick_step(x0, x1, p.integer_x);
  const PLINT xsub = p.integer_x && xstep == 1.0 ? 1 : 0;
  const double ystep = p.log_y ? 0.0 : tick_step(y0, y1, false);
  const char* y_log = p.log_y ? "l" : "";
  plcol0(kGrid);
  plbox("g", xstep, xsub, str("g", p.log_y ? "hl" : "").c_str(), ystep, 0);
  for (size_t k = 0; k < p.series.size(); ++k) {
    const LineSeries& s = p.series[k];
    if (s.lower.empty()) continue;
    plcol0(band_colour(k));
    for (auto [i, j] : runs(s.x.size(), [&](size_t i) { return !std::isnan(s.lower[i]); })) {
      std::vector<PLFLT> bx, by;
      for (size_t a = i; a < j; ++a) bx.push_back(s.x[a]), by.push_back(ty(s.lower[a]));
      for (size_t a = j; a-- > i;) bx.push_back(s.x[a]), by.push_back(ty(s.upper[a]));
      if (bx.size() >= 3) plfill(PLINT(bx.size()), bx.data(), by.data());
    }
  }
  for (size_t k = 0; k < p.series.size(); ++k) {
    const LineSeries& s = p.series[k];
    plcol0(series_colour(k));
    pllsty(series_style(k));
    plwidth(2.0);
    for (auto [i, j] : runs(s.x.size(), [&](size_t i) { return !std::isnan(s.y[i]); })) {
      std::vector<PLFLT> lx(s.x.begin() + long(i), s.x.begin() + long(j)), ly;
      for (size_t a = i; a < j; ++a) ly.push_back(ty(s.y[a]));
      if (lx.size() >= 2) plline(PLINT(lx.size()), lx.data(), ly.data());
      // Markers on short series, and always on a lone point (a line needs two).
      if (s.x.size() < 60 || lx.size() == 1) plstring(PLINT(lx.size()), lx.data(), ly.data(), "•");
    }
  }
  pllsty(1);
  plwidth(1.0);
  plcol0(kInk);
  draw_frame("bcnst", xstep, xsub, str("bcnstv", y_log).c_str(), ystep);
  plmtex("b", 3.0, 0.5, 0.5, p.x_label.c_str());
  plmtex("l", 6.0, 0.5, 0.5, p.y_label.c_str());
  if (!p.note.empty()) {
    plcol0(series_colour(7));
    plmtex("t", -2.0, 0.5, 0.5, p.note.c_str());
    plcol0(kInk);
  }
  draw_title_and_legend(p.title, labels, layout, false, styles);
}

// ---- bar plots ---------------------------------------------------------------------------

void draw_bar_plot(const BarPlot& p) {
  check_bar_plot(p);
  const size_t n = p.categories.size(), groups = p.groups.size();
  double lowest = 0, highest = 0;
  for (const BarGroup& g : p.groups)
    for (size_t i = 0; i < n; ++i) {
      lowest = std::min({lowest, g.value[i], g.lo.empty() ? 0.0 : g.lo[i]});
      highest = std::max({highest, g.value[i], g.hi.empty() ? 0.0 : g.hi[i]});
    }
  double y0 = lowest, y1 = highest > lowest ? highest + 0.05 * (highest - lowest) : lowest + 1;
  if (p.y_range) y0 = p.y_range->min, y1 = p.y_range->max;

  // Category labels run vertically when they would not fit side by side.
  pladv(0);
  set_text_height();
  const Page page = current_page();
  std::vector<std::string> labels;
  for (const BarGroup& g : p.groups) labels.push_back(g.label);
  const double box_chars = (page.width_mm / page.char_mm) - 10.5;
  double widest = 0;
  for (const std::string& c : p.categories) widest = std::max(widest, text_width_chars(c));
  const bool vertical = widest + 1.0 > box_chars / double(n);
  const LegendLayout layout = legend_layout(labels, box_chars);
  set_box(page, 8.5, 2.0, vertical ? widest + 3.5 : 4.2, layout.rows);
  plwind(-0.5, double(n) - 0.5, y0, y1);

  plcol0(kGrid);
  plbox("", 0, 0, "g", tick_step(y0, y1, false), 0);
  const double slot = 0.8 / double(groups);
  for (size_t k = 0; k < groups; ++k) {
    const BarGroup& g = p.groups[k];
    for (size_t i = 0; i < n; ++i) {
      const double left = double(i) - 0.4 + slot * double(k), right = left + slot * 0.92;
      const PLFLT bx[] = {left, right, right, left}, by[] = {0, 0, g.value[i], g.value[i]};
      plcol0(series_colour(k));
      plfill(4, bx, by);
      if (g.lo.empty()) continue;
      plcol0(kInk);
      PLFLT cx = 0.5 * (left + right), lo = g.lo[i], hi = g.hi[i];
      plerry(1, &cx, &lo, &hi);
    }
  }
  plcol0(kInk);
  draw_frame("bc", 1.0, 1, "bcnstv", tick_step(y0, y1, false));
  for (size_t i = 0; i < n; ++i) {
    const double pos = (double(i) + 0.5) / double(n);
    if (vertical)
      plmtex("bv", 0.6, pos, 1.0, p.categories[i].c_str());
    else
      plmtex("b", 1.4, pos, 0.5, p.categories[i].c_str());
  }
  plmtex("b", vertical ? widest + 2.2 : 3.0, 0.5, 0.5, p.x_label.c_str());
  plmtex("l", 6.0, 0.5, 0.5, p.y_label.c_str());
  draw_title_and_legend(p.title, labels, layout, true, {});
}

// ---- image grids -------------------------------------------------------------------------

constexpr int kGridTop = 72, kGridBottom = 34, kGridGap = 6;
constexpr int kGridMinWidth = 420;  // room for the key below the cells

// Where the cells go: a left margin wide enough for the row labels, columns wide enough for
// their titles (a crop narrower than its title is centred in its column).
struct GridLayout {
  int left_px, column_px, cell_px;
  PngSize size;
};
GridLayout grid_layout(const ImageGrid& g) {
  auto text_px = [](const std::string& s) { return int(std::ceil(text_width_chars(s) * kTextHeightPx)); };
  GridLayout l{100, g.cell_px, g.cell_px, {}};
  for (const ImageGridRow& r : g.rows) l.left_px = std::max(l.left_px, text_px(r.label) + 24);
  for (const std::string& t : g.column_titles) l.column_px = std::max(l.column_px, text_px(t) + 4);
  const int cols = int(g.column_titles.size()), rows = int(g.rows.size());
  l.size = {std::max(kGridMinWidth, l.left_px + cols * (l.column_px + kGridGap)),
            kGridTop + rows * (g.cell_px + kGridGap) + kGridBottom};
  return l;
}
constexpr char kGridKey[] = "depth: white near (-1), black far (+1)";

void draw_image_grid(const ImageGrid& g, const GridLayout& layout) {
  // Grey ramp: cmap1 index 0 (value -1, near) white to the last (value +1, far) black.
  constexpr int kLevels = 256;
  PLINT r[kLevels], gr[kLevels], b[kLevels];
  for (int i = 0; i < kLevels; ++i) r[i] = gr[i] = b[i] = kLevels - 1 - i;
  plscmap1n(kLevels);
  plscmap1(r, gr, b, kLevels);
  pladv(0);
  set_text_height();
  const double W = layout.size.width_px, H = layout.size.height_px;
  // Pixel rectangles (left, top, cell) to the normalised device coordinates plvpor takes.
  auto viewport = [&](double left, double top, double w, double h) {
    plvpor(left / W, (left + w) / W, 1 - (top + h) / H, 1 - top / H);
  };
  const int cell = g.cell_px;
  const int pitch = layout.column_px + kGridGap;
  viewport(layout.left_px, 0, double(g.column_titles.size()) * pitch - kGridGap, H);
  plwind(0, 1, 0, 1);
  plcol0(kInk);
  plmtex("t", -1.6, 0.5, 0.5, g.title.c_str());
  viewport(0, 0, W, H);
  plmtex("b", -1.2, 0.5, 0.5, kGridKey);
  for (size_t row = 0; row < g.rows.size(); ++row)
    for (size_t col = 0; col < g.column_titles.size(); ++col) {
      const GridImage& im = g.rows[row].images[col];
      viewport(layout.left_px + double(col) * pitch + (layout.column_px - cell) / 2,
               kGridTop + double(row) * (cell + kGridGap), cell, cell);
      plwind(0, im.cols, 0, im.rows);
      // plimage's matrix is [x][y] with y up; the image's row 0 is its top.
      std::vector<std::vector<PLFLT>> data(size_t(im.cols), std::vector<PLFLT>(size_t(im.rows)));
      std::vector<const PLFLT*> columns(size_t(im.cols));
      for (int x = 0; x < im.cols; ++x) {
        for (int y = 0; y < im.rows; ++y)
          data[size_t(x)][size_t(y)] =
              std::clamp(double(im.pixels[size_t(im.rows - 1 - y) * size_t(im.cols) + size_t(x)]), -1.0, 1.0);
        columns[size_t(x)] = data[size_t(x)].data();
      }
      plimagefr(columns.data(), im.cols, im.rows, 0, im.cols, 0, im.rows, -1, 1, -1, 1, nullptr,
                nullptr);
      plcol0(kInk);
      plbox("bc", 0, 0, "bc", 0, 0);
      if (row == 0) plmtex("t", 0.8, 0.5, 0.5, g.column_titles[col].c_str());
      if (col == 0) plmtex("lv", 0.8, 0.5, 1.0, g.rows[row].label.c_str());
    }
}

}  // namespace

std::vector<double> axis_ticks(double min, double max, bool integer) {
  std::vector<double> ticks;
  if (!(max > min) || !std::isfinite(min) || !std::isfinite(max)) {
    if (std::isfinite(min)) ticks.push_back(min);
    return ticks;
  }
  const double raw = (max - min) / 6, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * magnitude;
  for (const double m : {1.0, 2.0, 2.5, 5.0})
    if (m * magnitude >= raw && (!integer || m * magnitude == std::round(m * magnitude))) {
      step = m * magnitude;
      break;
    }
  if (integer) step = std::max(1.0, std::round(step));
  const double first = std::ceil(min / step - 1e-9);
  for (int k = 0;; ++k) {
    const double t = (first + k) * step;
    if (t > max + 1e-9 * step) break;
    ticks.push_back(t);
  }
  return ticks;
}

PngSize image_grid_size(const ImageGrid& grid) {
  return grid_layout(grid).size;
}

void write_line_plot(const std::string& path, const LinePlot& plot, PngSize size) {
  write_line_panels(path, {plot}, size);
}

void write_line_panels(const std::string& path, const std::vector<LinePlot>& panels,
                       PngSize panel_size) {
  if (panels.empty()) throw Error(str("plot '", path, "': no panels (expected at least one)"));
  PngSize size = panel_size;
  size.height_px *= int(panels.size());
  Figure figure(path, size);
  plssub(1, PLINT(panels.size()));
  for (const LinePlot& p : panels) draw_line_plot(p);
  figure.finish();
}

void write_bar_plot(const std::string& path, const BarPlot& plot, PngSize size) {
  check_bar_plot(plot);
  Figure figure(path, size);
  draw_bar_plot(plot);
  figure.finish();
}

void write_image_grid(const std::string& path, const ImageGrid& grid) {
  check_image_grid(grid);
  const GridLayout layout = grid_layout(grid);
  Figure figure(path, layout.size);
  draw_image_grid(grid, layout);
  figure.finish();
}

std::string base64_encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    unsigned v = 0;
    for (size_t k = 0; k < 3; ++k)
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (size_t k = 0; k < 4; ++k)
      out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

std::string embed_png_data_uri(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(str("embed PNG '", path, "': cannot open it for reading"));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  const std::string data = bytes.str();
  static constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (data.compare(0, 8, kSignature, 8) != 0)
    throw Error(str("embed PNG '", path, "': not a PNG (expected the 8-byte PNG signature, found ",
                    data.size(), " bytes that do not start with it)"));
  return "data:image/png;base64," + base64_encode(data);
}

}  // namespace transteleop::plot
