// Writes the pages the browser check opens, from real figures of core/plot:
//   DIR/report.html  a self-contained report: a line plot with bands, a grouped bar plot and an
//                    image grid, each embedded as a data URI (every image must load);
//   DIR/broken.html  the same figures plus two images that cannot load, one a missing file and
//                    one a data URI of bytes that are no image (the check must report exactly
//                    these two).
//   browser_report_page DIR
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/plot/plot.h"

namespace transteleop::plot {
namespace {

// The fraction of values below each threshold, for a curve like the paper's Fig. 5 (a).
LineSeries fraction_below(const std::string& label, const std::vector<double>& errors) {
  LineSeries s{label, {}, {}, {}, {}};
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.01 * k;
    double below = 0;
    for (const double e : errors) below += e < t;
    const double f = below / double(errors.size());
    // A binomial standard error band, two sigma each side.
    const double half = 2 * std::sqrt(f * (1 - f) / double(errors.size()));
    s.x.push_back(t);
    s.y.push_back(f);
    s.lower.push_back(std::max(0.0, f - half));
    s.upper.push_back(std::min(1.0, f + half));
  }
  return s;
}

// A depth crop of a disc (near) on the far background, normalised to [-1, 1].
GridImage disc(int n, double cx, double cy, double radius) {
  GridImage im{n, n, std::vector<float>(size_t(n * n), 1.0f)};
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double r = std::hypot(x - cx, y - cy) / radius;
      if (r < 1) im.pixels[size_t(y * n + x)] = float(-1 + 1.2 * r * r);
    }
  return im;
}

std::string img_tag(const std::string& alt, const std::string& src) {
  std::string tag = "<figure><img alt=\"";
  tag += alt;
  tag += "\" src=\"";
  tag += src;
  tag += "\"><figcaption>";
  tag += alt;
  tag += "</figcaption></figure>\n";
  return tag;
}

void write_page(const std::string& path, const std::string& title, const std::string& body) {
  std::ofstream out(path);
  out << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << title
      << "</title></head>\n<body><h1>" << title << "</h1>\n" << body << "</body></html>\n";
  if (!out) throw Error(str("browser page '", path, "': cannot write it"));
}

void run(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  // Three methods' max joint errors: evenly spread over known intervals.
  std::vector<std::vector<double>> errors(3);
  for (int i = 0; i < 200; ++i) {
    errors[0].push_back(0.002 * i * 0.5);
    errors[1].push_back(0.002 * i * 0.8);
    errors[2].push_back(0.002 * i);
  }
  LinePlot curve{"max joint error", "threshold (rad)", "fraction of frames below threshold",
                 Range{0, 0.4}, Range{0, 1}, false, false, "",
                 {fraction_below("robotonly", errors[0]), fraction_below("transteleop", errors[1]),
                  fraction_below("teachnet", errors[2])}};
  write_line_plot((dir / "curve.png").string(), curve);

  BarPlot bars{"mean absolute error per joint", "joint", "mean absolute error (rad)",
               {"FFJ3", "FFJ2", "MFJ3", "MFJ2", "THJ5", "THJ4"},
               {{"transteleop", {0.05, 0.04, 0.06, 0.05, 0.12, 0.08}, {0.04, 0.03, 0.05, 0.04, 0.1, 0.07},
                 {0.06, 0.05, 0.07, 0.06, 0.14, 0.09}},
                {"teachnet", {0.06, 0.05, 0.07, 0.06, 0.14, 0.09}, {}, {}}},
               {}};
  write_bar_plot((dir / "bars.png").string(), bars);

  ImageGrid grid{"test frames", {"human input", "STN-warped input", "generated", "ground truth"}, {}, 96};
  for (int r = 0; r < 2; ++r) {
    ImageGridRow row{str("frame ", r + 1), {}};
    for (int c = 0; c < 4; ++c) row.images.push_back(disc(96, 40 + 5 * c, 50 - 4 * r, 25 + 3 * c));
    grid.rows.push_back(row);
  }
  write_image_grid((dir / "grid.png").string(), grid);

  std::string body;
  for (const char* name : {"curve", "bars", "grid"}) {
    const std::string png = (dir / (std::string(name) + ".png")).string();
    body += img_tag(name, embed_png_data_uri(png));
  }
  write_page((dir / "report.html").string(), "browser check: report", body);
  std::string broken = body;
  broken += img_tag("missing file", "no-such-figure.png");
  // Bytes that are no image. (A PNG cut short would not do: Chromium shows its top rows and
  // reports it loaded.)
  broken += img_tag("data URI of no image", "data:image/png;base64," + base64_encode("not a PNG at all"));
  write_page((dir / "broken.html").string(), "browser check: two broken images", broken);
}

}  // namespace
}  // namespace transteleop::plot

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: browser_report_page DIR\n");
    return 2;
  }
  try {
    transteleop::plot::run(argv[1]);
  } catch (const transteleop::Error& e) {
    std::fprintf(stderr, "browser_report_page: %s\n", e.what());
    return 1;
  }
  return 0;
}
