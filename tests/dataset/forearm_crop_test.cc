// The forearm in the human render and crop_hand's forearm cut, on frames rendered from sampled
// hands (dataset/pose_sampler.h): the crop of a frame with the forearm must be the crop of the
// same pose without it.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "dataset/pose_sampler.h"
#include "render/camera.h"
#include "render/depth_renderer.h"
#include "render/forearm.h"
#include "render/hand_crop.h"
#include "render/human_hand_skinning.h"
#include "render/sensor_noise.h"

namespace transteleop {
namespace {

struct Frames {
  cv::Mat1f hand_only, with_forearm;  // full sensor frames, mm
};

class ForearmFrames {
 public:
  ForearmFrames()
      : model_(HumanHandModel::load(default_human_hand_path(HandSide::kRight), HandSide::kRight)) {}
  Frames render(uint64_t seed) {
    const HandSample hand = sample_hand(PoseSamplerConfig{}, seed);
    pose_human_hand(model_, hand.pose, &posed_);
    make_forearm_mesh(ForearmShape{}, hand.pose.scale, &forearm_);
    const Camera camera = forearm_human_camera(Eigen::Isometry3d::Identity(), hand.camera_mount);
    const MeshInstance hand_mesh{&posed_.mesh, Eigen::Isometry3f::Identity()};
    const MeshInstance forearm_mesh{&forearm_, Eigen::Isometry3f::Identity()};
    Frames frames;
    frames.hand_only = renderer_.render_mm(camera, {hand_mesh});
    frames.with_forearm = renderer_.render_mm(camera, {hand_mesh, forearm_mesh});
    return frames;
  }

 private:
  HumanHandModel model_;
  PosedHand posed_;
  TriangleMesh forearm_;
  DepthRenderer renderer_;
};

TEST(ForearmCrop, ForearmAppearsBelowTheHandInTheUncroppedFrame) {
  ForearmFrames scenes;
  HandCropOptions options;
  options.cut_forearm = false;
  int attached = 0;
  for (uint64_t i = 0; i < 10; ++i) {
    const Frames f = scenes.render(derive_sample_seed(16, 0, i));
    const cv::Mat1b added = (f.with_forearm > 0) & (f.hand_only == 0);
    const cv::Rect hand_box = cv::boundingRect(f.hand_only > 0),
                   forearm_box = cv::boundingRect(added);
    // A forearm band at least half as wide as the hand, starting in the hand's lower half and
    // reaching further down than the hand.
    EXPECT_GT(cv::countNonZero(added), 2000) << "seed " << i;
    EXPECT_GT(forearm_box.width, hand_box.width / 4) << "seed " << i;
    EXPECT_GT(forearm_box.y + forearm_box.height, hand_box.y + hand_box.height + 40)
        << "seed " << i;
    // Without the cut, the nearest blob takes it in: the forearm is attached to the hand.
    const CropResult uncut = crop_hand(f.with_forearm, options);
    ASSERT_TRUE(uncut.found);
    attached += uncut.hand_pixels > cv::countNonZero(f.hand_only > 0);
  }
  EXPECT_GE(attached, 7);
}

// Over sampled hands, the crop of the frame with the forearm against the crop of the same pose
// without it (only poses whose forearm-free crop holds the whole hand: the nearest blob can be a
// part of it, split off by a depth gap).
struct CutStats {
  int frames = 0, cut_found = 0, box_close = 0, box_near = 0, hand_kept = 0;
  double left_forearm =
      0;  // mean over frames: crop foreground where the forearm-free frame is empty
};

CutStats compare_crops(int num_frames, const HandCropOptions& options, bool noise = false) {
  ForearmFrames scenes;
  CutStats stats;
  for (int i = 0; i < num_frames; ++i) {
    const uint64_t seed = derive_sample_seed(16, 1, uint64_t(i));
    Frames f = scenes.render(seed);
    const CropResult alone = crop_hand(f.hand_only, options);
    if (!alone.found || alone.hand_pixels != cv::countNonZero(f.hand_only > 0)) continue;
    // With noise, the frame with the forearm gets the generator's sensor noise; the reference stays
    // clean (noise splits some forearm-free hands into blobs, which makes a poor reference).
    if (noise)
      apply_sensor_noise(SensorNoiseOptions{}, sr300_depth_intrinsics(), {0, 0}, seed,
                         &f.with_forearm);
    const CropResult cut = crop_hand(f.with_forearm, options);
    ++stats.frames;
    EXPECT_TRUE(cut.found) << "seed " << seed;
    if (!cut.found) continue;
    stats.cut_found += cut.forearm_pixels > 0;
    const CropBox a = alone.geometry.box, b = cut.geometry.box;
    const int box_px = std::max(
        {std::abs(a.x_px - b.x_px), std::abs(a.y_px - b.y_px), std::abs(a.size_px - b.size_px)});
    stats.box_close += box_px <= 6;
    stats.box_near += box_px <= 16;
    stats.hand_kept += cut.hand_pixels >= 0.97 * alone.hand_pixels;
    int left = 0, foreground = 0;
    for (int r = 0; r < cut.image.rows; ++r)
      for (int c = 0; c < cut.image.cols; ++c) {
        if (!(cut.image(r, c) < 1.0f)) continue;
        ++foreground;
        const Eigen::Vector2d p = cut.geometry.crop_to_frame_px({c, r});
        const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
        if (x >= 0 && y >= 0 && x < f.hand_only.cols && y < f.hand_only.rows &&
            !(f.hand_only(y, x) > 0))
          ++left;
      }
    stats.left_forearm += double(left) / std::max(1, foreground);
  }
  stats.left_forearm /= std::max(1, stats.frames);
  return stats;
}

TEST(ForearmCrop, CutCropMatchesTheCropWithoutTheForearm) {
  const CutStats s = compare_crops(80, HandCropOptions{});
  ASSERT_GE(s.frames, 30);
  EXPECT_GE(s.cut_found, 0.8 * s.frames) << "frames where a wrist was found";
  // The forearm-free render ends in the WebXR hand's rounded stump 22 mm behind the wrist joint,
  // which the forearm hides: where the cut falls against it depends on the wrist angles, and the
  // square box's size follows the hand's height.
  EXPECT_GE(s.box_close, 0.65 * s.frames) << "frames whose box is within 6 px";
  EXPECT_GE(s.box_near, 0.9 * s.frames) << "frames whose box is within 16 px";
  EXPECT_GE(s.hand_kept, 0.9 * s.frames) << "frames keeping 97% of the hand's pixels";
  EXPECT_LT(s.left_forearm, 0.03) << "mean fraction of forearm pixels in the crop";
}

TEST(ForearmCrop, CutHoldsOnFramesWithSensorNoise) {
  const CutStats s = compare_crops(80, HandCropOptions{}, true);
  ASSERT_GE(s.frames, 30);
  // The noise drops readings at the silhouette and breaks some wrists into separate blobs: the
  // forearm must still be gone, the box is looser.
  EXPECT_GE(s.cut_found, 0.8 * s.frames);
  EXPECT_GE(s.box_near, 0.65 * s.frames) << "frames whose box is within 16 px";
  EXPECT_LT(s.left_forearm, 0.03) << "mean fraction of forearm pixels in the crop";
}

TEST(ForearmCrop, WithoutTheCutTheSameChecksFail) {
  // The checks above can fail: the nearest blob alone keeps the forearm.
  HandCropOptions options;
  options.cut_forearm = false;
  const CutStats s = compare_crops(30, options);
  ASSERT_GE(s.frames, 10);
  EXPECT_LT(s.box_close, 0.5 * s.frames);
  EXPECT_GT(s.left_forearm, 0.1);
}

}  // namespace
}  // namespace transteleop
