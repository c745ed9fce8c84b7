#include "runtime/depth_source.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "render/depth_png.h"
#include "render/hand_crop.h"
#include "tests/core/error_text.h"
#include "tests/core/temp_dir.h"
#include "tests/render/human_hand_test_support.h"
#include "tests/runtime/runtime_test_support.h"

namespace transteleop {
namespace {

using testing::error_of;
using testing::moving_disc_frame;

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

// ---- PNG directory ----

// Writes frames 0..n-1 under names that sort in frame order but are written in another order.
void write_sequence(const TempDir& dir, int n) {
  for (int k = n - 1; k >= 0; --k)
    write_depth_png_u16((dir / str("frame_", char('a' + k), ".png")).string(),
                        moving_disc_frame(k));
}

TEST(PngDirectorySourceTest, PlaysTheFilesInNameOrderAtTheRate) {
  TempDir dir;
  write_sequence(dir, 4);
  std::ofstream(dir / "notes.txt") << "not a frame";  // only .png files are frames
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 20.0, .loop = false});
  ASSERT_EQ(source.files().size(), 4u);
  EXPECT_EQ(std::filesystem::path(source.files()[0]).filename(), "frame_a.png");
  EXPECT_EQ(source.frame_size(), cv::Size(640, 480));

  // The play starts at the first poll (t = 5 s): frame k shows from 5 + k / 20 on.
  DepthFrame f;
  const double times[] = {5.0, 5.01, 5.05, 5.149, 5.15};
  const int64_t ids[] = {0, 0, 1, 2, 3};
  for (int i = 0; i < 5; ++i) {
    SCOPED_TRACE(times[i]);
    ASSERT_TRUE(source.latest(times[i], &f));
    EXPECT_EQ(f.frame_id, ids[i]);
    EXPECT_NEAR(f.capture_time_s, 5.0 + double(ids[i]) / 20.0, 1e-12);
    EXPECT_TRUE(same_pixels(f.depth_mm, moving_disc_frame(int(ids[i]))));
    EXPECT_FALSE(source.finished());
  }
  // After the last frame's period: finished, and the last frame stays the newest.
  ASSERT_TRUE(source.latest(5.2, &f));
  EXPECT_EQ(f.frame_id, 3);
  EXPECT_TRUE(source.finished());
}

TEST(PngDirectorySourceTest, LoopStartsAgainWithNewFrameIds) {
  TempDir dir;
  write_sequence(dir, 3);
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0, .loop = true});
  DepthFrame f;
  ASSERT_TRUE(source.latest(0.0, &f));
  ASSERT_TRUE(source.latest(0.45, &f));  // frame 4 = file 1
  EXPECT_EQ(f.frame_id, 4);
  EXPECT_NEAR(f.capture_time_s, 0.4, 1e-12);
  EXPECT_TRUE(same_pixels(f.depth_mm, moving_disc_frame(1)));
  EXPECT_FALSE(source.finished());
}

TEST(PngDirectorySourceTest, AnUnreadableFileIsAnErrorOnceThenTheLastGoodFrameStays) {
  TempDir dir;
  write_sequence(dir, 3);
  std::ofstream(dir / "frame_b.png", std::ios::trunc) << "broken";
  PngDirectorySource source({.directory = dir.path().string(), .rate_hz = 10.0, .loop = false});
  DepthFrame f;
  ASSERT_TRUE(source.latest(0.0, &f));
  EXPECT_EQ(f.frame_id, 0);
  const std::string message = error_of([&] { source.latest(0.1, &f); });
  EXPECT_NE(message.find("frame 1"), std::string::npos) << message;
  EXPECT_NE(message.find("frame_b.png"), std::string::npos) << message;
  ASSERT_TRUE(source.latest(0.15, &f));  // not read again: frame 0 is still the newest
  EXPECT_EQ(f.frame_id, 0);
  ASSERT_TRUE(source.latest(0.2, &f));  // the play goes on
  EXPECT_EQ(f.frame_id, 2);
}

TEST(PngDirectorySourceTest, RejectsWhatIsNotADepthFrameDirectory) {
  TempDir dir;
  EXPECT_NE(error_of([&] {
              PngDirectorySource({.directory = (dir / "missing").string()});
            }).find("not a directory"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              PngDirectorySource({.directory = dir.path().string()});
            }).find("no .png files"),
            std::string::npos);
  write_png((dir / "a.png").string(), cv::Mat1b(48, 64, uchar(9)));  // 8-bit: not depth
  EXPECT_NE(error_of([&] { PngDirectorySource({.directory = dir.path().string()}); }).find("a.png"),
            std::string::npos);
  write_depth_png_u16((dir / "a.png").string(), moving_disc_frame(0));
  EXPECT_NE(error_of([&] {
              PngDirectorySource({.directory = dir.path().string(), .rate_hz = 0.0});
            }).find("rate_hz = 0"),
            std::string::npos);
}

// ---- Pushed frames ----

TEST(PushedFrameSourceTest, GivesTheNewestPushedFrameWithIncreasingIds) {
  PushedFrameSource source({640, 480}, "test topic");
  DepthFrame f;
  EXPECT_FALSE(source.latest(0.0, &f));
  source.push({.depth_mm = moving_disc_frame(0), .capture_time_s = 1.0});
  source.push({.depth_mm = moving_disc_frame(1), .capture_time_s = 1.1});
  ASSERT_TRUE(source.latest(2.0, &f));
  EXPECT_EQ(f.frame_id, 1);
  EXPECT_EQ(f.capture_time_s, 1.1);
  EXPECT_TRUE(same_pixels(f.depth_mm, moving_disc_frame(1)));
  EXPECT_FALSE(source.finished());
  source.finish();
  EXPECT_TRUE(source.finished());
}

// ---- The scripted motion ----

TEST(ScriptedHandMotionTest, OpensAndClosesPeriodicallyInsideTheLimits) {
  const ScriptedHandMotion motion({.period_s = 4.0, .seed = 3});
  for (int d = 0; d < kNumDigits; ++d) {
    SCOPED_TRACE(d);
    const double lag = motion.lag_s(d);
    EXPECT_GE(lag, 0.0);
    EXPECT_LT(lag, 0.15 * 4.0);
    EXPECT_NEAR(motion.closing(d, lag), 0.0, 1e-12);                        // open
    EXPECT_NEAR(motion.closing(d, lag + 2.0), motion.amplitude(d), 1e-12);  // closed
    EXPECT_GE(motion.amplitude(d), 0.8);
    EXPECT_LE(motion.amplitude(d), 1.0);
  }
  const std::array<double, kNumHandDofs>& open = open_hand_angles_rad();
  const std::array<double, kNumHandDofs>& fist = fist_angles_rad();
  const int index_pip = static_cast<int>(HandDof::kIndexPipFlexion);
  const double lag = motion.lag_s(1);  // the index finger
  EXPECT_NEAR(motion.pose_at(lag).angles_rad[index_pip], open[index_pip], 1e-12);
  EXPECT_NEAR(motion.pose_at(lag + 2.0).angles_rad[index_pip],
              open[index_pip] + motion.amplitude(1) * (fist[index_pip] - open[index_pip]), 1e-12);
  for (double t = 0.0; t < 8.0; t += 0.05) {
    const HandPose p = motion.pose_at(t);
    EXPECT_NO_THROW(check_hand_pose(p)) << "t = " << t;
    const HandPose later = motion.pose_at(t + 4.0);
    for (int i = 0; i < kNumHandDofs; ++i) EXPECT_NEAR(p.angles_rad[i], later.angles_rad[i], 1e-9);
  }
}

TEST(ScriptedHandMotionTest, TheSeedDecidesTheMotion) {
  const ScriptedHandMotion a({.seed = 1}), b({.seed = 1}), c({.seed = 2});
  bool differs = false;
  for (int d = 0; d < kNumDigits; ++d) {
    EXPECT_EQ(a.lag_s(d), b.lag_s(d));
    EXPECT_EQ(a.amplitude(d), b.amplitude(d));
    differs |= a.lag_s(d) != c.lag_s(d);
  }
  EXPECT_TRUE(differs);
  EXPECT_NE(error_of([] { ScriptedHandMotion({.period_s = 0.0}); }).find("period_s"),
            std::string::npos);
  EXPECT_NE(error_of([] { ScriptedHandMotion({.min_amplitude = 1.5}); }).find("min_amplitude"),
            std::string::npos);
}

// ---- The synthetic renderer ----

bool hand_mesh_present() {
  const std::string path = testing_support::generic_hand_path(HandSide::kRight);
  if (std::filesystem::exists(path)) return true;
  ADD_FAILURE()
      << "the WebXR hand mesh " << path
      << " is missing: run scripts/setup.sh to fetch it (npm @webxr-input-profiles/assets)";
  return false;
}

TEST(SyntheticHandSourceTest, RendersTheHandAndForearmTheCropFinds) {
  ASSERT_TRUE(hand_mesh_present());
  SyntheticHandSource source({.rate_hz = 30.0, .motion = {.period_s = 4.0, .seed = 5}});
  EXPECT_EQ(source.frame_size(), cv::Size(640, 480));
  DepthFrame f;
  ASSERT_TRUE(source.latest(10.0, &f));
  EXPECT_EQ(f.frame_id, 0);
  EXPECT_EQ(f.capture_time_s, 10.0);
  ASSERT_EQ(f.depth_mm.type(), CV_16UC1);
  ASSERT_EQ(f.depth_mm.size(), cv::Size(640, 480));
  const CropResult crop = crop_hand(f.depth_mm);
  ASSERT_TRUE(crop.found) << crop.failure;
  EXPECT_GT(crop.hand_pixels, 2000);
  EXPECT_GT(crop.forearm_pixels, 0);  // the forearm is in view and cut off at the wrist
  // At 30 Hz, 0.1 s later is frame 3, captured at 10.1.
  ASSERT_TRUE(source.latest(10.1, &f));
  EXPECT_EQ(f.frame_id, 3);
  EXPECT_NEAR(f.capture_time_s, 10.1, 1e-12);
}

TEST(SyntheticHandSourceTest, TheHandClosesHalfAPeriodLater) {
  ASSERT_TRUE(hand_mesh_present());
  SyntheticHandSource source(
      {.motion = {.period_s = 4.0, .seed = 5, .max_lag_fraction = 0.0, .min_amplitude = 1.0},
       .sensor_noise = false});
  const CropResult open = crop_hand(source.render_at(0.0, 0));
  const CropResult fist = crop_hand(source.render_at(2.0, 0));
  ASSERT_TRUE(open.found) << open.failure;
  ASSERT_TRUE(fist.found) << fist.failure;
  // The curled fingers cover much less of the image than the open hand.
  EXPECT_LT(fist.hand_pixels, 0.8 * open.hand_pixels)
      << "open " << open.hand_pixels << " px, fist " << fist.hand_pixels << " px";
  // One period on, the same pose: the same frame, pixel for pixel.
  EXPECT_TRUE(same_pixels(source.render_at(4.0, 0), source.render_at(0.0, 0)));
}

TEST(SyntheticHandSourceTest, SameSeedSameFramesWithNoise) {
  ASSERT_TRUE(hand_mesh_present());
  const SyntheticSourceOptions options{.motion = {.seed = 9}};
  SyntheticHandSource a(options), b(options);
  DepthFrame fa, fb;
  ASSERT_TRUE(a.latest(0.0, &fa));
  ASSERT_TRUE(b.latest(0.0, &fb));
  ASSERT_TRUE(a.latest(0.5, &fa));
  ASSERT_TRUE(b.latest(0.5, &fb));
  EXPECT_TRUE(same_pixels(fa.depth_mm, fb.depth_mm));
  // The noise is real: the same pose without it differs.
  SyntheticSourceOptions clean = options;
  clean.sensor_noise = false;
  SyntheticHandSource c(clean);
  EXPECT_FALSE(same_pixels(c.render_at(0.5, 0), fa.depth_mm));
  // Another seed, another motion.
  SyntheticHandSource d({.motion = {.seed = 10}});
  DepthFrame fd;
  ASSERT_TRUE(d.latest(0.0, &fd));
  ASSERT_TRUE(d.latest(0.5, &fd));
  EXPECT_FALSE(same_pixels(fd.depth_mm, fa.depth_mm));
}

TEST(SyntheticHandSourceTest, RejectsBadOptionsNamingThem) {
  EXPECT_NE(error_of([] { validate_synthetic_source({.rate_hz = -1.0}); }).find("rate_hz = -1"),
            std::string::npos);
  SyntheticSourceOptions o;
  o.mount.distance_m = 0.0;
  EXPECT_NE(error_of([&] { validate_synthetic_source(o); }).find("distance"), std::string::npos);
}

}  // namespace
}  // namespace transteleop
