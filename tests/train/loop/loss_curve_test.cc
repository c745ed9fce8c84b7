#include "train/loop/loss_curve.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/core/temp_dir.h"

namespace transteleop {
namespace {

TEST(LossCurveTest, TicksAreRoundMultiplesInsideTheRange) {
  EXPECT_EQ(curve_ticks(1, 139, true), (std::vector<double>{25, 50, 75, 100, 125}));
  EXPECT_EQ(curve_ticks(1, 3, true), (std::vector<double>{1, 2, 3}));  // epochs: no 1.5, 2.5
  const std::vector<double> unit = curve_ticks(0, 1, false);
  ASSERT_EQ(unit.size(), 6u);
  for (size_t k = 0; k < unit.size(); ++k) EXPECT_NEAR(unit[k], 0.2 * double(k), 1e-12);
  EXPECT_EQ(curve_ticks(5, 5, true), (std::vector<double>{5}));
  for (const double hi : {7.0, 42.0, 139.0, 2340.0, 123456.0}) {
    const std::vector<double> t = curve_ticks(1, hi, true);
    ASSERT_GE(t.size(), 3u) << hi;
    EXPECT_LE(t.size(), 8u) << hi;
    for (const double x : t) {
      EXPECT_GE(x, 1) << hi;
      EXPECT_LE(x, hi) << hi;
      EXPECT_EQ(x, std::round(x)) << "integer axis, " << hi;
    }
  }
}

TEST(LossCurveTest, WritesOnePanelPerGroup) {
  const TempDir dir;
  const std::string path = (dir / "loss_curve.png").string();
  CurvePanel a{"training loss", "step", {{"total", {1, 2, 3}, {1.0, 0.5, 0.25}}}};
  CurvePanel b{"validation", "epoch", {{"val", {1, 2}, {0.3, 0.2}}}};
  write_curve_png(path, {a, b});
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 900);
  EXPECT_EQ(img.rows, 720);
}

}  // namespace
}  // namespace transteleop
