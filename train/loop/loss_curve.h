// The run's loss-curve PNG: one panel per series group (training losses by step, validation
// error by epoch), linear x, log10 y, drawn with core/plot (PLplot) like every other figure.
#pragma once

#include <string>
#include <vector>

namespace transteleop {

struct CurveSeries {
  std::string name;
  std::vector<double> x, y;  // same length; points with a non-positive or non-finite y (log
                             // axis) or a non-finite x are left out, breaking the line there
};

struct CurvePanel {
  std::string title;    // e.g. "training loss (per step)"
  std::string x_label;  // e.g. "step"
  std::vector<CurveSeries> series;
  std::string y_label = "loss (log scale)";
};

// The x-axis tick positions of a panel over [xmin, xmax] (plot::axis_ticks): the multiples of a
// round step (1, 2, 2.5 or 5 times a power of ten) that fall in the range, about 4-8 of them;
// with `integer` (steps, epochs) only whole numbers.
std::vector<double> curve_ticks(double xmin, double xmax, bool integer);

// Writes the panels stacked vertically (each 900 x 360 px) to `path` (PNG); a panel without a
// plottable point says "no data yet". Throws Error naming the file when it cannot be written,
// and the series when x and y differ in length.
void write_curve_png(const std::string& path, const std::vector<CurvePanel>& panels);

}  // namespace transteleop
