#include "train/loop/run_curve.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "train/loop/loss_curve.h"

namespace transteleop {

std::vector<double> centred_moving_mean(const std::vector<double>& y, size_t half) {
  const size_t n = y.size();
  std::vector<double> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;
    int count = 0;
    for (size_t j = i >= half ? i - half : 0; j <= std::min(n - 1, i + half); ++j)
      if (std::isfinite(y[j])) sum += y[j], ++count;
    out.push_back(count ? sum / count : NAN);
  }
  return out;
}

void write_run_curve(const RunLog& log, const std::string& model_kind, const std::string& path) {
  const std::vector<std::vector<double>>& steps = log.steps();
  const std::vector<std::string>& header = log.step_header();
  CurvePanel train_panel{"training loss (per step; " + model_kind + ")", "step", {}};
  const size_t n = steps.size(), half = n / 200;
  for (size_t c = RunLog::kFirstTermColumn; c < header.size(); ++c) {
    CurveSeries s{header[c] + (half ? str(" (mean of ", 2 * half + 1, " steps)") : ""), {}, {}};
    std::vector<double> values(n);
    for (size_t i = 0; i < n; ++i) {
      s.x.push_back(steps[i][0]);
      values[i] = steps[i][c];
    }
    s.y = centred_moving_mean(values, half);
    train_panel.series.push_back(std::move(s));
  }
  CurvePanel val_panel{"validation mean joint error (rad, per epoch)", "epoch", {}};
  CurveSeries v{"val mean |error| rad", {}, {}}, t{"train total loss", {}, {}};
  for (auto& r : log.epochs()) {
    v.x.push_back(r[0] + 1);
    v.y.push_back(r[4]);
    t.x.push_back(r[0] + 1);
    t.y.push_back(r[3]);
  }
  val_panel.series = {v, t};
  val_panel.y_label = "error (rad), loss (log scale)";
  write_curve_png(path, {train_panel, val_panel});
}

}  // namespace transteleop
