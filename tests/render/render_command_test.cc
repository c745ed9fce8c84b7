// `transteleop render` end to end: the binary, its PNGs and its errors.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include "render/depth_png.h"
#include "render/render_config.h"
#include "tests/core/temp_dir.h"

namespace transteleop {
namespace {

struct CliRun {
  int exit_code;
  std::string output;  // stdout + stderr
};

CliRun run_cli(const std::string& args) {
  const std::string cmd = std::string(TT_CLI_BINARY) + " " + args + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe.get())) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

TEST(RenderCommand, RobotFrameAndCropAreWritten) {
  const TempDir dir;
  const std::string out = (dir / "robot").string();
  const CliRun r = run_cli("render --hand robot --joints rh_FFJ3=0.8,rh_FFJ2=0.8 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const cv::Mat1f full = read_depth_png_mm(out + "/robot_depth.png");
  EXPECT_EQ(full.cols, 640);
  EXPECT_EQ(full.rows, 480);
  const cv::Mat1f crop = read_depth_png_mm(out + "/robot_crop_depth.png");
  EXPECT_EQ(crop.cols, 96);
  EXPECT_EQ(crop.rows, 96);
  // The hand is 0.5 m in front of the frontal camera: its crop holds readings around 500 mm.
  int hand = 0;
  for (int r2 = 0; r2 < crop.rows; ++r2)
    for (int c = 0; c < crop.cols; ++c)
      if (crop(r2, c) > 0) {
        ++hand;
        EXPECT_GT(crop(r2, c), 300.0f);
        EXPECT_LT(crop(r2, c), 700.0f);
      }
  EXPECT_GT(hand, 96 * 96 / 10);
  EXPECT_NE(r.output.find("\"keypoints_crop_px\""), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out + "/robot_crop_view.png"));
}

TEST(RenderCommand, HumanFrameWithNoiseIsSeeded) {
  const TempDir dir;
  const std::string a = (dir / "human_a").string(), b = (dir / "human_b").string();
  ASSERT_EQ(run_cli("render --hand human --pose index_pip_flexion=1.0 --seed 5 --out " + a).exit_code, 0);
  ASSERT_EQ(run_cli("render --hand human --pose index_pip_flexion=1.0 --seed 5 --out " + b).exit_code, 0);
  const cv::Mat1f da = read_depth_png_mm(a + "/human_depth.png");
  const cv::Mat1f db = read_depth_png_mm(b + "/human_depth.png");
  EXPECT_EQ(cv::norm(da, db, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::countNonZero(da), 5000);
}

TEST(RenderCommand, BadInputGivesClearErrors) {
  const TempDir dir;
  const std::string out = (dir / "bad").string();
  CliRun r = run_cli("render --hand robot --joints rh_FFJ33=0.1 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("rh_FFJ3"), std::string::npos) << r.output;  // closest valid name
  r = run_cli("render --hand robot --strict --joints rh_FFJ3=3.0 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("rh_FFJ3"), std::string::npos) << r.output;
  r = run_cli("render --hand human --pose index_pip_flexon=1 --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("index_pip_flexion"), std::string::npos) << r.output;
  r = run_cli("render --hand hman");
  EXPECT_EQ(r.exit_code, 1);
  r = run_cli("render --hnad robot");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--hand"), std::string::npos) << r.output;
  r = run_cli("render --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--joints"), std::string::npos);
}

TEST(RenderConfig, ShippedDefaultConfigMatchesBuiltInDefaults) {
  const RenderConfig file =
      read_render_config(ConfigReader::load(std::string(TT_SOURCE_DIR) + "/configs/render/default.yaml"));
  const RenderConfig builtin = read_render_config(ConfigReader::parse("", "empty"));
  EXPECT_DOUBLE_EQ(file.forearm_camera.distance_m, builtin.forearm_camera.distance_m);
  EXPECT_DOUBLE_EQ(file.forearm_camera.elevation_rad, builtin.forearm_camera.elevation_rad);
  EXPECT_TRUE(file.forearm_camera.target_wrist_m.isApprox(builtin.forearm_camera.target_wrist_m));
  EXPECT_DOUBLE_EQ(file.sensor_noise.sigma_quadratic_mm_per_m2, builtin.sensor_noise.sigma_quadratic_mm_per_m2);
  EXPECT_DOUBLE_EQ(file.human_crop.max_depth_mm, builtin.human_crop.max_depth_mm);
  EXPECT_EQ(file.robot_crop.padding_px, builtin.robot_crop.padding_px);
}

TEST(RenderConfig, RejectsUnknownKeysAndBadValues) {
  EXPECT_THROW(read_render_config(ConfigReader::parse("sensor_noise:\n  sigma_mn_mm: 1\n", "t.yaml")), Error);
  try {
    read_render_config(ConfigReader::parse("forearm_camera:\n  distance_m: -1\n", "t.yaml"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("distance"), std::string::npos) << e.what();
  }
  try {
    read_render_config(ConfigReader::parse("human_crops: {}\n", "t.yaml"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'human_crop'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace transteleop
