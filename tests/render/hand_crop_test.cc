#include "render/hand_crop.h"
#include "render/keypoint_crop.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "render/depth_renderer.h"
#include "render/primitive_meshes.h"

namespace transteleop {
namespace {

Camera sr300_camera() {
  Camera camera;
  camera.intrinsics = sr300_depth_intrinsics();
  return camera;
}

TriangleMesh wall_mesh(double z_m) {
  TriangleMesh m;
  const float z = static_cast<float>(z_m);
  m.vertices = {{-2, -2, z}, {2, -2, z}, {2, 2, z}, {-2, 2, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

Eigen::Isometry3f at(const Eigen::Vector3d& p) {
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.translation() = p.cast<float>();
  return T;
}

// The bounding box, count and mean of the pixels with 0 < d <= max_mm, computed here
// independently of the crop code.
struct Foreground {
  cv::Rect box;
  int count = 0;
  double mean_mm = 0.0;
};
Foreground foreground(const cv::Mat1f& depth, double max_mm) {
  const cv::Mat1b mask = (depth > 0) & (depth <= max_mm);
  Foreground f;
  f.box = cv::boundingRect(mask);
  f.count = cv::countNonZero(mask);
  f.mean_mm = cv::mean(depth, mask)[0];
  return f;
}

// A sphere "hand" at 0.33 m in front of a wall at 0.8 m (beyond the 450 mm cut-off).
struct SphereScene {
  TriangleMesh sphere = make_sphere_mesh(0.04, 48, 24);
  TriangleMesh wall = wall_mesh(0.8);
  Eigen::Vector3d centre_m{0.05, -0.03, 0.33};
  std::vector<MeshInstance> instances() const {
    return {{&sphere, at(centre_m)}, {&wall, Eigen::Isometry3f::Identity()}};
  }
};

TEST(HandCropTest, SphereHandIsCentredAndNormalized) {
  DepthRenderer renderer;
  const SphereScene scene;
  const Camera camera = sr300_camera();
  const cv::Mat1f depth = renderer.render_mm(camera, scene.instances());
  const HandCropOptions options;
  const CropResult crop = crop_hand(depth, options);
  ASSERT_TRUE(crop.found) << crop.failure;
  ASSERT_EQ(crop.image.rows, 96);
  ASSERT_EQ(crop.image.cols, 96);

  // Box: the hand's pixel bounds +-10 px, squared.
  const Foreground fg = foreground(depth, 450.0);
  EXPECT_EQ(crop.hand_pixels, fg.count);
  const int side = std::max(fg.box.width, fg.box.height) + 20;
  EXPECT_EQ(crop.geometry.box.size_px, side);
  EXPECT_NEAR(crop.geometry.box.x_px + side / 2.0, fg.box.x + fg.box.width / 2.0, 1.0);
  EXPECT_NEAR(crop.geometry.box.y_px + side / 2.0, fg.box.y + fg.box.height / 2.0, 1.0);
  EXPECT_NEAR(crop.window.centre_mm, fg.mean_mm, 1e-3);
  EXPECT_DOUBLE_EQ(crop.window.half_range_mm, 125.0);

  // The sphere centre projects to the middle of the crop.
  const Eigen::Vector2d centre_crop =
      crop.geometry.frame_to_crop_px(project_px(camera.intrinsics, scene.centre_m));
  EXPECT_NEAR(centre_crop.x(), 47.5, 1.0);
  EXPECT_NEAR(centre_crop.y(), 47.5, 1.0);
  // The nearest point (the sphere's pole toward the camera, z = 290 mm, a mesh vertex) is the
  // crop's minimum; the corners are background.
  double min_value = 0.0;
  cv::minMaxLoc(crop.image, &min_value);
  const double nearest_mm = 1000.0 * (scene.centre_m.z() - 0.04);
  EXPECT_NEAR(min_value, (nearest_mm - crop.window.centre_mm) / 125.0, 0.01);
  EXPECT_LT(min_value, -0.05);  // nearer than the mean
  EXPECT_EQ(crop.image(0, 0), 1.0f);
  EXPECT_EQ(crop.image(95, 95), 1.0f);
  // Every crop value is either background (+1) or a sphere depth normalized into the cube.
  for (int i = 0; i < 96 * 96; ++i) {
    const float v = crop.image(i);
    EXPECT_TRUE(v == 1.0f || (v > -0.5f && v < 0.5f)) << v;
  }
}

TEST(HandCropTest, NearestNeighbourSamplingReadsTheFramePixelUnderEachCropPixel) {
  DepthRenderer renderer;
  const SphereScene scene;
  const cv::Mat1f depth = renderer.render_mm(sr300_camera(), scene.instances());
  const CropResult crop = crop_hand(depth);
  ASSERT_TRUE(crop.found);
  for (int i = 0; i < 96; ++i)
    for (int j = 0; j < 96; ++j) {
      const Eigen::Vector2d p = crop.geometry.crop_to_frame_px({j, i});
      const int x = static_cast<int>(std::floor(p.x() + 0.5)), y = static_cast<int>(std::floor(p.y() + 0.5));
      float expected = 1.0f;
      if (x >= 0 && y >= 0 && x < 640 && y < 480) {
        const float d = depth(y, x);
        if (d > 0 && d <= 450 && std::abs(d - crop.window.centre_mm) <= 125)
          expected = static_cast<float>((d - crop.window.centre_mm) / 125.0);
      }
      ASSERT_NEAR(crop.image(i, j), expected, 1e-6) << i << "," << j;
    }
  // The mapping round-trips.
  const Eigen::Vector2d p(123.4, 77.7);
  EXPECT_TRUE(crop.geometry.crop_to_frame_px(crop.geometry.frame_to_crop_px(p)).isApprox(p, 1e-12));
}

TEST(HandCropTest, WindowRenderCropsExactlyLikeTheFullFrame) {
  DepthRenderer renderer;
  const SphereScene scene;
  const Camera camera = sr300_camera();
  // The scene as the dataset sees it: only the hand (a wall beyond 450 mm is dropped anyway).
  const std::vector<MeshInstance> hand = {scene.instances()[0]};
  const cv::Mat1f full = renderer.render_mm(camera, hand);
  // Window: the projected vertex bounds + 1 px, clipped to the frame.
  Eigen::AlignedBox2d bounds;
  for (const Eigen::Vector3f& v : scene.sphere.vertices)
    bounds.extend(project_px(camera.intrinsics, v.cast<double>() + scene.centre_m));
  const cv::Rect window = cv::Rect(cv::Point(int(std::floor(bounds.min().x())) - 1, int(std::floor(bounds.min().y())) - 1),
                                   cv::Point(int(std::ceil(bounds.max().x())) + 2, int(std::ceil(bounds.max().y())) + 2)) &
                          cv::Rect(0, 0, 640, 480);
  cv::Mat1f part;
  renderer.render_mm(camera, hand, window, &part);
  ASSERT_LT(part.total(), full.total() / 4);
  const CropResult a = crop_hand(full), b = crop_hand(part, {}, window.tl());
  ASSERT_TRUE(a.found && b.found);
  EXPECT_EQ(a.geometry.box.x_px, b.geometry.box.x_px);
  EXPECT_EQ(a.geometry.box.y_px, b.geometry.box.y_px);
  EXPECT_EQ(a.geometry.box.size_px, b.geometry.box.size_px);
  EXPECT_EQ(a.window.centre_mm, b.window.centre_mm);
  EXPECT_EQ(a.seed_px, b.seed_px);
  EXPECT_EQ(0, std::memcmp(a.image.data, b.image.data, 96 * 96 * sizeof(float)));
}

TEST(HandCropTest, SpecksNearerThanTheHandAreSkipped) {
  DepthRenderer renderer;
  const SphereScene scene;
  cv::Mat1f depth = renderer.render_mm(sr300_camera(), scene.instances());
  const CropResult clean = crop_hand(depth);
  // A 3x3 speck at 200 mm far from the hand, and a lone pixel at 150 mm.
  depth(cv::Rect(40, 40, 3, 3)).setTo(200.0f);
  depth(400, 600) = 150.0f;
  const CropResult crop = crop_hand(depth);
  ASSERT_TRUE(crop.found);
  EXPECT_EQ(crop.geometry.box.x_px, clean.geometry.box.x_px);
  EXPECT_EQ(crop.geometry.box.size_px, clean.geometry.box.size_px);
  EXPECT_EQ(crop.hand_pixels, clean.hand_pixels);
  EXPECT_EQ(cv::countNonZero(crop.image != clean.image), 0);
}

TEST(HandCropTest, ForearmBehindTheHandIsCutByTheExtentAndKeepOnlyHandMasksOtherObjects) {
  DepthRenderer renderer;
  const SphereScene scene;
  // A second object inside the box and the cube but disconnected from the hand (a small cube
  // beside it at a similar depth, on the fingers' side: below the hand is the forearm's side, cut).
  const TriangleMesh other = make_box_mesh({0.01, 0.01, 0.01});
  std::vector<MeshInstance> instances = scene.instances();
  instances.push_back({&other, at(scene.centre_m + Eigen::Vector3d(0.045, -0.045, 0.0))});
  const cv::Mat1f depth = renderer.render_mm(sr300_camera(), instances);
  HandCropOptions options;
  const CropResult kept = crop_hand(depth, options);
  options.keep_only_hand = true;
  const CropResult masked = crop_hand(depth, options);
  ASSERT_TRUE(kept.found && masked.found);
  EXPECT_EQ(kept.hand_pixels, masked.hand_pixels);
  // The release behaviour keeps the other object's pixels; the masked crop drops them.
  EXPECT_GT(cv::countNonZero(kept.image < 1.0f), cv::countNonZero(masked.image < 1.0f) + 5);
}

TEST(HandCropTest, ForearmAttachedBelowTheHandIsCutAtTheNeck) {
  // A "palm" (a flat disc 90 mm across, facing the camera) with a "forearm" (a cylinder 50 mm
  // across, its axis in the image's down direction) touching its lower edge: one blob. The cut
  // must keep the disc and drop the cylinder below it; the disc alone has no neck and is kept whole.
  DepthRenderer renderer;
  const TriangleMesh palm = make_cylinder_mesh(0.045, 0.02, 64);
  const TriangleMesh forearm = make_cylinder_mesh(0.025, 0.20, 32);
  Eigen::Isometry3f T_forearm = at({0.0, 0.035 + 0.10, 0.35});
  T_forearm.linear() = Eigen::AngleAxisf(float(M_PI / 2), Eigen::Vector3f::UnitX()).toRotationMatrix();
  const std::vector<MeshInstance> alone = {{&palm, at({0.0, 0.0, 0.35})}};
  std::vector<MeshInstance> with_forearm = alone;
  with_forearm.push_back({&forearm, T_forearm});
  const cv::Mat1f hand_only = renderer.render_mm(sr300_camera(), alone);
  const cv::Mat1f both = renderer.render_mm(sr300_camera(), with_forearm);
  HandCropOptions options;
  options.wrist_margin = 0.0;  // cut at the neck itself: the disc's lower edge
  const CropResult reference = crop_hand(hand_only, options);
  const CropResult cut = crop_hand(both, options);
  options.cut_forearm = false;
  const CropResult uncut = crop_hand(both, options);
  ASSERT_TRUE(reference.found && cut.found && uncut.found);
  EXPECT_EQ(reference.forearm_pixels, 0);
  EXPECT_EQ(reference.hand_pixels, cv::countNonZero(hand_only > 0));
  // The forearm joins the blob without the cut and leaves it with the cut.
  EXPECT_GT(uncut.hand_pixels, reference.hand_pixels + 2000);
  EXPECT_GT(cut.forearm_pixels, 2000);
  EXPECT_NEAR(cut.hand_pixels, reference.hand_pixels, 0.03 * reference.hand_pixels);
  EXPECT_NEAR(cut.geometry.box.y_px, reference.geometry.box.y_px, 3);
  EXPECT_NEAR(cut.geometry.box.size_px, reference.geometry.box.size_px, 6);
  // The default margin moves the cut wrist_margin neck widths further: the forearm is
  // 50 mm * f / 350 mm = 68 px wide, so about 0.15 * 68 rows of 68 px more.
  options = HandCropOptions{};
  const CropResult margin = crop_hand(both, options);
  ASSERT_TRUE(margin.found);
  EXPECT_NEAR(margin.hand_pixels - cut.hand_pixels, 0.15 * 68 * 68, 250);
  // Bad cut options are errors naming the field.
  options.wrist_widening = 0.9;
  EXPECT_THROW(validate_hand_crop(options), Error);
  options = HandCropOptions{};
  options.wrist_margin = -1;
  EXPECT_THROW(validate_hand_crop(options), Error);
}

TEST(HandCropTest, HandAtTheImageCornerIsPaddedWithBackground) {
  DepthRenderer renderer;
  SphereScene scene;
  const Camera camera = sr300_camera();
  // Put the sphere so it is cut by the top-left corner of the image.
  scene.centre_m = unproject_m(camera.intrinsics, {5, 8}, 0.3);
  const cv::Mat1f depth = renderer.render_mm(camera, scene.instances());
  const CropResult crop = crop_hand(depth);
  ASSERT_TRUE(crop.found);
  EXPECT_LT(crop.geometry.box.x_px, 0);
  EXPECT_LT(crop.geometry.box.y_px, 0);
  EXPECT_EQ(crop.image(0, 0), 1.0f);
  EXPECT_GT(cv::countNonZero(crop.image < 1.0f), 500);
}

TEST(HandCropTest, NoHandIsAResultWithTheReasonAndBadFramesAreErrors) {
  const cv::Mat1f nothing(480, 640, 0.0f);
  const CropResult none = crop_hand(nothing);
  EXPECT_FALSE(none.found);
  EXPECT_NE(none.failure.find("640x480"), std::string::npos) << none.failure;
  EXPECT_NE(none.failure.find("450"), std::string::npos) << none.failure;
  EXPECT_EQ(cv::countNonZero(none.image != 1.0f), 0);  // a valid all-background image
  // Only far readings, and only specks.
  const cv::Mat1f far(480, 640, 900.0f);
  EXPECT_FALSE(crop_hand(far).found);
  cv::Mat1f specks(480, 640, 0.0f);
  specks(10, 10) = 300.0f;
  specks(cv::Rect(100, 100, 4, 4)).setTo(320.0f);
  const CropResult speck = crop_hand(specks);
  EXPECT_FALSE(speck.found);
  EXPECT_NE(speck.failure.find("min_hand_pixels"), std::string::npos) << speck.failure;

  EXPECT_THROW(crop_hand(cv::Mat1f()), Error);
  try {
    crop_hand(cv::Mat(480, 640, CV_8UC3, cv::Scalar(0)));
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("CV_32FC1 or CV_16UC1"), std::string::npos) << e.what();
  }
  HandCropOptions bad;
  bad.cube_size_mm = 0.0;
  EXPECT_THROW(crop_hand(nothing, bad), Error);
  EXPECT_THROW(crop_around_keypoints(nothing, {}), Error);
}

TEST(HandCropTest, Uint16FramesCropLikeTheirFloatValues) {
  DepthRenderer renderer;
  const SphereScene scene;
  const cv::Mat1f depth = renderer.render_mm(sr300_camera(), scene.instances());
  const cv::Mat_<uint16_t> u16 = depth_mm_to_u16(depth);
  const CropResult a = crop_hand(u16), b = crop_hand(depth_u16_to_mm(u16));
  ASSERT_TRUE(a.found);
  EXPECT_EQ(cv::countNonZero(a.image != b.image), 0);
  EXPECT_EQ(a.hand_pixels, b.hand_pixels);
}

TEST(HandCropTest, KeypointCropMapsProjectedPointsToTheRightCropPixels) {
  // Markers (small fronto-parallel squares, 14 px wide) at known 3D points in front of a plane;
  // after the crop, the crop pixel at each keypoint must read that marker's depth.
  DepthRenderer renderer;
  const Camera camera = frontal_robot_camera();
  const Eigen::Isometry3d T_camera_world = camera.T_world_camera.inverse();
  const std::vector<Eigen::Vector3d> points_world = {
      {0.0, 0.0, 0.25}, {0.03, -0.01, 0.43}, {-0.04, 0.0, 0.33}, {0.05, 0.02, 0.3}, {-0.02, -0.02, 0.4}};
  std::vector<TriangleMesh> markers;
  std::vector<MeshInstance> instances;
  markers.reserve(points_world.size() + 1);
  std::vector<double> marker_depth_mm;
  for (const Eigen::Vector3d& p : points_world) {
    const Eigen::Vector3d pc = T_camera_world * p;
    const double half = 7.0 / camera.intrinsics.fx_px * pc.z();  // 7 px
    TriangleMesh m;
    for (const Eigen::Vector2d& corner : {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1)})
      m.vertices.push_back((pc + Eigen::Vector3d(corner.x() * half, corner.y() * half, 0)).cast<float>());
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    markers.push_back(m);
    marker_depth_mm.push_back(1000.0 * pc.z());
  }
  markers.push_back(wall_mesh(0.6));
  for (size_t i = 0; i + 1 < markers.size(); ++i) instances.push_back({&markers[i], Eigen::Isometry3f::Identity()});
  instances.push_back({&markers.back(), Eigen::Isometry3f::Identity()});  // wall in the camera frame
  Camera camera_at_origin = camera;
  camera_at_origin.T_world_camera = Eigen::Isometry3d::Identity();  // markers are in camera coords
  const cv::Mat1f depth = renderer.render_mm(camera_at_origin, instances);

  const std::vector<Eigen::Vector2d> keypoints = project_keypoints_px(camera, points_world);
  const CropResult crop = crop_around_keypoints(depth, keypoints);
  ASSERT_TRUE(crop.found) << crop.failure << " (" << cv::countNonZero(depth) << " readings)";
  ASSERT_EQ(crop.keypoints_crop_px.size(), keypoints.size());
  // The box: the keypoint pixels' bounds, padded by 10 and squared.
  int x_min = 1 << 30, x_max = -x_min, y_min = x_min, y_max = -x_min;
  for (const Eigen::Vector2d& k : keypoints) {
    x_min = std::min(x_min, int(std::lround(k.x())));
    x_max = std::max(x_max, int(std::lround(k.x())));
    y_min = std::min(y_min, int(std::lround(k.y())));
    y_max = std::max(y_max, int(std::lround(k.y())));
  }
  EXPECT_EQ(crop.geometry.box.size_px, std::max(x_max - x_min, y_max - y_min) + 1 + 20);
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const Eigen::Vector2d& kc = crop.keypoints_crop_px[i];
    ASSERT_GE(kc.x(), 0);
    ASSERT_LT(kc.x(), 96);
    const int j = static_cast<int>(std::floor(kc.x() + 0.5)), r = static_cast<int>(std::floor(kc.y() + 0.5));
    const double expected = (marker_depth_mm[i] - crop.window.centre_mm) / 125.0;
    EXPECT_NEAR(crop.image(r, j), expected, 1e-3) << "keypoint " << i;
    // And it maps back onto the keypoint.
    EXPECT_TRUE(crop.geometry.crop_to_frame_px(kc).isApprox(keypoints[i], 1e-9));
  }
  // Points behind the camera are an error.
  EXPECT_THROW(project_keypoints_px(camera, {{0.0, -1.0, 0.35}}), Error);
}

TEST(HandCropTest, KeypointCropOnAWindowEqualsTheFullFrame) {
  DepthRenderer renderer;
  const Camera camera = sr300_camera();
  const SphereScene scene;
  const std::vector<MeshInstance> hand = {scene.instances()[0]};
  const std::vector<Eigen::Vector2d> keypoints = {
      project_px(camera.intrinsics, scene.centre_m + Eigen::Vector3d(-0.03, -0.03, 0)),
      project_px(camera.intrinsics, scene.centre_m + Eigen::Vector3d(0.03, 0.035, 0))};
  const CropBox box = keypoint_crop_box(keypoints, 10);
  const cv::Rect window = cv::Rect(box.x_px, box.y_px, box.size_px, box.size_px) & cv::Rect(0, 0, 640, 480);
  cv::Mat1f part;
  renderer.render_mm(camera, hand, window, &part);
  const cv::Mat1f full = renderer.render_mm(camera, hand);
  const CropResult a = crop_around_keypoints(full, keypoints), b = crop_around_keypoints(part, keypoints, {}, window.tl());
  ASSERT_TRUE(a.found && b.found);
  EXPECT_EQ(a.window.centre_mm, b.window.centre_mm);
  EXPECT_EQ(0, std::memcmp(a.image.data, b.image.data, 96 * 96 * sizeof(float)));
  // No reading in the box: not found, with the reason.
  const CropResult empty = crop_around_keypoints(cv::Mat1f(480, 640, 0.0f), keypoints);
  EXPECT_FALSE(empty.found);
  EXPECT_NE(empty.failure.find("keypoint box"), std::string::npos) << empty.failure;
}

}  // namespace
}  // namespace transteleop
