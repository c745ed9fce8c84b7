#include "train/loop/loss_curve.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace transteleop {

namespace {

constexpr int kWidth = 900, kHeight = 360;
constexpr int kLeft = 80, kRight = 20, kTop = 40, kBottom = 50;

const cv::Scalar kColours[] = {{200, 80, 30}, {40, 40, 210}, {40, 160, 40},
                               {160, 40, 160}, {20, 150, 200}, {90, 90, 90}};

std::string tick_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Puts text with its centre at x (kept inside the image) and its baseline at y.
void put_centred(cv::Mat3b& img, const std::string& text, int x, int y, double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
  const int left = std::clamp(x - size.width / 2, 2, std::max(2, img.cols - size.width - 2));
  cv::putText(img, text, {left, y}, cv::FONT_HERSHEY_SIMPLEX, scale, {0, 0, 0}, 1, cv::LINE_AA);
}

void draw_panel(cv::Mat3b& img, const CurvePanel& panel) {
  img.setTo(cv::Vec3b(255, 255, 255));
  const int x0 = kLeft, x1 = kWidth - kRight, y0 = kTop, y1 = kHeight - kBottom;
  double xmin = INFINITY, xmax = -INFINITY, lmin = INFINITY, lmax = -INFINITY;
  bool integer_x = true;
  for (auto& s : panel.series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!(s.y[i] > 0) || !std::isfinite(s.y[i]) || !std::isfinite(s.x[i])) continue;
      integer_x = integer_x && s.x[i] == std::round(s.x[i]);
      xmin = std::min(xmin, s.x[i]);
      xmax = std::max(xmax, s.x[i]);
      lmin = std::min(lmin, std::log10(s.y[i]));
      lmax = std::max(lmax, std::log10(s.y[i]));
    }
  cv::putText(img, panel.title, {kLeft, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);
  cv::rectangle(img, {x0, y0}, {x1, y1}, {0, 0, 0}, 1);
  if (!(xmax >= xmin)) {
    cv::putText(img, "no data yet", {x0 + 20, (y0 + y1) / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.6,
                {90, 90, 90}, 1, cv::LINE_AA);
    return;
  }
  if (xmax == xmin) xmax = xmin + 1;
  lmin = std::floor(lmin * 2) / 2;
  lmax = std::ceil(lmax * 2) / 2;
  if (lmax <= lmin) lmax = lmin + 0.5;
  auto px = [&](double x) { return int(std::lround(x0 + (x - xmin) / (xmax - xmin) * (x1 - x0))); };
  auto py = [&](double y) {
    return int(std::lround(y1 - (std::log10(y) - lmin) / (lmax - lmin) * (y1 - y0)));
  };
  // Grid at every half decade, labelled.
  for (double l = lmin; l <= lmax + 1e-9; l += 0.5) {
    const int y = py(std::pow(10.0, l));
    cv::line(img, {x0, y}, {x1, y}, {225, 225, 225}, 1);
    cv::putText(img, tick_text(std::pow(10.0, l)), {5, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                {0, 0, 0}, 1, cv::LINE_AA);
  }
  for (const double x : curve_ticks(xmin, xmax, integer_x)) {
    cv::line(img, {px(x), y1}, {px(x), y1 + 4}, {0, 0, 0}, 1);
    put_centred(img, integer_x ? std::to_string(std::llround(x)) : tick_text(x), px(x), y1 + 18, 0.4);
  }
  put_centred(img, panel.x_label, (x0 + x1) / 2, y1 + 40, 0.45);
  int legend_width = 0;  // the legend sits right-aligned inside the box, however long its names
  for (const CurveSeries& s : panel.series) {
    int baseline = 0;
    legend_width = std::max(legend_width, cv::getTextSize(s.name, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &baseline).width);
  }
  const int legend_x = std::max(x0 + 10, x1 - 10 - legend_width);
  for (size_t k = 0; k < panel.series.size(); ++k) {
    const CurveSeries& s = panel.series[k];
    const cv::Scalar colour = kColours[k % std::size(kColours)];
    cv::Point prev;
    bool have = false;
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!(s.y[i] > 0) || !std::isfinite(s.y[i])) {
        have = false;
        continue;
      }
      const cv::Point p(px(s.x[i]), py(s.y[i]));
      if (have) cv::line(img, prev, p, colour, 1, cv::LINE_AA);
      if (s.x.size() < 60) cv::circle(img, p, 2, colour, -1, cv::LINE_AA);
      prev = p;
      have = true;
    }
    cv::putText(img, s.name, {legend_x, y0 + 18 + 18 * int(k)}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                colour, 1, cv::LINE_AA);
  }
}

}  // namespace

std::vector<double> curve_ticks(double xmin, double xmax, bool integer) {
  std::vector<double> ticks;
  if (!(xmax > xmin) || !std::isfinite(xmin) || !std::isfinite(xmax)) {
    if (std::isfinite(xmin)) ticks.push_back(xmin);
    return ticks;
  }
  const double raw = (xmax - xmin) / 6, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * magnitude;
  for (const double m : {1.0, 2.0, 2.5, 5.0})
    if (m * magnitude >= raw && (!integer || m * magnitude == std::round(m * magnitude))) {
      step = m * magnitude;
      break;
    }
  if (integer) step = std::max(1.0, std::round(step));
  const double first = std::ceil(xmin / step - 1e-9);
  for (int k = 0;; ++k) {
    const double t = (first + k) * step;
    if (t > xmax + 1e-9 * step) break;
    ticks.push_back(t);
  }
  return ticks;
}

void write_curve_png(const std::string& path, const std::vector<CurvePanel>& panels) {
  cv::Mat3b img(kHeight * int(std::max<size_t>(1, panels.size())), kWidth, cv::Vec3b(255, 255, 255));
  for (size_t k = 0; k < panels.size(); ++k) {
    cv::Mat3b roi = img.rowRange(int(k) * kHeight, int(k + 1) * kHeight);
    draw_panel(roi, panels[k]);
  }
  const std::string tmp = path + ".partial.png";
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, img);
  } catch (const cv::Exception& e) {
    throw Error(str("loss curve '", path, "': cannot write: ", e.what()));
  }
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0)
    throw Error(str("loss curve '", path, "': cannot write the PNG"));
}

}  // namespace transteleop
