#include "train/loop/loss_curve.h"

#include <cmath>

#include "core/error.h"
#include "core/plot/plot.h"

namespace transteleop {

namespace {

constexpr plot::PngSize kPanelSize{900, 360};

// A panel as a log-y line plot: the unplottable points become NaN gaps; x ticks on whole
// numbers when every x is one (steps, epochs).
plot::LinePlot to_line_plot(const CurvePanel& panel) {
  plot::LinePlot p;
  p.title = panel.title;
  p.x_label = panel.x_label;
  p.y_label = panel.y_label;
  p.log_y = true;
  p.integer_x = true;
  bool any_point = false;
  for (const CurveSeries& s : panel.series) {
    if (s.x.size() != s.y.size())
      throw Error(str("loss curve panel '", panel.title, "': series '", s.name,
                      "': x and y must have the same length, found ", s.x.size(), " x and ",
                      s.y.size(), " y"));
    plot::LineSeries line{s.name, {}, {}, {}, {}};
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i])) continue;
      const bool plottable = s.y[i] > 0 && std::isfinite(s.y[i]);
      line.x.push_back(s.x[i]);
      line.y.push_back(plottable ? s.y[i] : NAN);
      any_point = any_point || plottable;
      p.integer_x = p.integer_x && s.x[i] == std::round(s.x[i]);
    }
    if (!line.x.empty()) p.series.push_back(std::move(line));
  }
  if (!any_point) p.note = "no data yet";
  return p;
}

}  // namespace

std::vector<double> curve_ticks(double xmin, double xmax, bool integer) {
  return plot::axis_ticks(xmin, xmax, integer);
}

void write_curve_png(const std::string& path, const std::vector<CurvePanel>& panels) {
  std::vector<plot::LinePlot> plots;
  for (const CurvePanel& panel : panels) plots.push_back(to_line_plot(panel));
  if (plots.empty()) plots.push_back(to_line_plot(CurvePanel{"loss curve", "step", {}}));
  plot::write_line_panels(path, plots, kPanelSize);
}

}  // namespace transteleop
