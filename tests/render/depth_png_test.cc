#include "render/depth_png.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "render/depth_renderer.h"
#include "tests/core/temp_dir.h"

namespace transteleop {
namespace {

TEST(DepthPngTest, SixteenBitRoundTripInMillimetres) {
  cv::Mat1f depth(30, 40, 0.0f);
  for (int r = 0; r < 30; ++r)
    for (int c = 10; c < 40; ++c) depth(r, c) = 300.0f + 7.3f * r + 0.5f * c;
  const TempDir dir;
  const std::string path = (dir / "roundtrip.png").string();
  write_depth_png_mm(path, depth);
  const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw.type(), CV_16UC1);
  const cv::Mat_<uint16_t> back = read_depth_png_u16(path);
  EXPECT_EQ(cv::countNonZero(back != depth_mm_to_u16(depth)), 0);
  const cv::Mat1f back_mm = read_depth_png_mm(path);
  EXPECT_EQ(back_mm(0, 0), 0.0f);
  EXPECT_NEAR(back_mm(29, 39), depth(29, 39), 0.5);
}

TEST(DepthPngTest, BadFilesAreErrorsNamingThePath) {
  const TempDir dir;
  const std::string missing = (dir / "missing.png").string();
  try {
    read_depth_png_u16(missing);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos);
  }
  const std::string colour = (dir / "colour.png").string();
  write_png(colour, cv::Mat3b(4, 4, cv::Vec3b(1, 2, 3)));
  try {
    read_depth_png_u16(colour);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("16-bit single-channel"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3 channel"), std::string::npos) << e.what();
  }
  EXPECT_THROW(
      write_depth_png_mm((dir / "no_such_folder" / "x.png").string(), cv::Mat1f(2, 2, 1.0f)),
      Error);
  EXPECT_THROW(write_depth_png_mm((dir / "empty.png").string(), cv::Mat1f()), Error);
}

TEST(DepthPngTest, FalseColourHasBlackBackgroundAndDistinctNearFar) {
  cv::Mat1f depth(10, 30, 0.0f);
  depth(cv::Rect(10, 0, 10, 10)).setTo(300.0f);
  depth(cv::Rect(20, 0, 10, 10)).setTo(400.0f);
  const cv::Mat3b view = false_colour_depth(depth);
  EXPECT_EQ(view(5, 5), cv::Vec3b(0, 0, 0));
  EXPECT_NE(view(5, 15), cv::Vec3b(0, 0, 0));
  EXPECT_NE(view(5, 15), view(5, 25));
  // Near is the red end (R > B), far the blue end (B > R).
  EXPECT_GT(view(5, 15)[2], view(5, 15)[0]);
  EXPECT_GT(view(5, 25)[0], view(5, 25)[2]);

  cv::Mat1f crop(4, 4, 1.0f);
  crop(1, 1) = -1.0f;
  crop(2, 2) = 0.9f;
  const cv::Mat3b crop_view = false_colour_crop(crop);
  EXPECT_EQ(crop_view(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_NE(crop_view(1, 1), cv::Vec3b(0, 0, 0));
  EXPECT_NE(crop_view(1, 1), crop_view(2, 2));
}

TEST(DepthPngTest, ContactSheetTilesRowMajor) {
  std::vector<cv::Mat3b> tiles;
  for (int i = 0; i < 5; ++i) tiles.emplace_back(8, 8, cv::Vec3b(uchar(40 * i + 10), 0, 0));
  const cv::Mat3b sheet = contact_sheet(tiles, 2, {16, 16}, {}, 2);
  EXPECT_EQ(sheet.cols, 2 * 16 + 3 * 2);
  EXPECT_EQ(sheet.rows, 3 * 16 + 4 * 2);
  for (int i = 0; i < 5; ++i) {
    const int x = 2 + (i % 2) * 18 + 8, y = 2 + (i / 2) * 18 + 8;
    EXPECT_EQ(sheet(y, x)[0], 40 * i + 10) << "tile " << i;
  }
  EXPECT_EQ(sheet(0, 0), cv::Vec3b(48, 48, 48));  // the gap
  EXPECT_EQ(sheet(2 + 2 * 18 + 8, 2 + 18 + 8), cv::Vec3b(48, 48, 48));  // the empty 6th cell
  EXPECT_THROW(contact_sheet({}, 2, {16, 16}), Error);
  EXPECT_THROW(contact_sheet(tiles, 0, {16, 16}), Error);
  EXPECT_THROW(contact_sheet(tiles, 2, {16, 16}, {"only one caption"}), Error);
  EXPECT_NO_THROW(contact_sheet(tiles, 3, {96, 96}, {"a", "b", "c", "d", "e"}));
}

}  // namespace
}  // namespace transteleop
