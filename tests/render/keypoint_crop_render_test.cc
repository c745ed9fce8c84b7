// The keypoint crop rendered at crop resolution (render/hand_crop.h keypoint_crop_camera +
// crop_keypoint_render) against the keypoint crop of a sensor-resolution render.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "core/error.h"
#include "render/camera.h"
#include "render/depth_renderer.h"
#include "render/hand_crop.h"
#include "render/keypoint_crop.h"
#include "render/kinematics.h"
#include "render/primitive_meshes.h"
#include "render/robot_loader.h"
#include "render/shadow_builtin.h"

namespace transteleop {
namespace {

TEST(KeypointCropRender, CropCameraPixelCentresAreTheCropPixelCentres) {
  // Projecting through the crop camera = projecting through the frame camera, then
  // CropGeometry::frame_to_crop_px; both for boxes inside and overlapping the frame.
  const Camera frame = frontal_robot_camera();
  std::mt19937_64 rng(3);
  for (const CropBox box : {CropBox{200, 150, 240}, CropBox{-30, 400, 131}, CropBox{600, -5, 96}}) {
    const Camera crop = keypoint_crop_camera(frame, box, 96);
    EXPECT_EQ(crop.intrinsics.width_px, 96);
    EXPECT_EQ(crop.intrinsics.height_px, 96);
    CropGeometry geometry;
    geometry.box = box;
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector3d p_camera(std::uniform_real_distribution<double>(-0.2, 0.2)(rng),
                                     std::uniform_real_distribution<double>(-0.2, 0.2)(rng),
                                     std::uniform_real_distribution<double>(0.3, 0.8)(rng));
      const Eigen::Vector3d p_world = frame.T_world_camera * p_camera;
      const Eigen::Vector2d expected = geometry.frame_to_crop_px(project_world_px(frame, p_world));
      EXPECT_LT((project_world_px(crop, p_world) - expected).norm(), 1e-9);
    }
  }
  EXPECT_THROW(keypoint_crop_camera(frame, CropBox{0, 0, 0}, 96), Error);
}

TEST(KeypointCropRender, WallCropIsTheFrameCropAndOutsideTheFrameIsBackground) {
  // A fronto-parallel wall: every sample reads the same depth in both crops, so they agree
  // exactly, including the samples whose frame pixel lies outside the sensor (background in both).
  Camera camera;
  camera.intrinsics = sr300_depth_intrinsics();
  TriangleMesh wall;
  wall.vertices = {{-2, -2, 0.4f}, {2, -2, 0.4f}, {2, 2, 0.4f}, {-2, 2, 0.4f}};
  wall.triangles = {{0, 1, 2}, {0, 2, 3}};
  const std::vector<MeshInstance> scene = {{&wall, Eigen::Isometry3f::Identity()}};
  DepthRenderer renderer;
  const cv::Mat1f full = renderer.render_mm(camera, scene);
  KeypointCropOptions options;
  options.padding_px = 0;
  // Keypoints spanning a box that sticks out of the frame's left and top edges.
  const std::vector<Eigen::Vector2d> keypoints = {{-40.0, -20.0}, {100.0, 130.0}};
  const CropBox box = keypoint_crop_box(keypoints, options.padding_px);
  const CropResult expected = crop_around_keypoints(full, keypoints, options);
  cv::Mat1f small;
  renderer.render_mm(keypoint_crop_camera(camera, box, 96), scene, cv::Rect(0, 0, 96, 96), &small);
  CropResult got;
  crop_keypoint_render(small, box, camera.intrinsics, keypoints, options, &got);
  ASSERT_TRUE(expected.found);
  ASSERT_TRUE(got.found);
  EXPECT_NEAR(got.window.centre_mm, expected.window.centre_mm, 1e-3);
  EXPECT_GT(cv::countNonZero(expected.image == 1.0f), 500);  // the outside-the-frame band
  double max_diff = 0.0;
  cv::minMaxLoc(cv::abs(got.image - expected.image), nullptr, &max_diff);
  EXPECT_LT(max_diff, 1e-5);
  ASSERT_EQ(got.keypoints_crop_px.size(), 2u);
  EXPECT_LT((got.keypoints_crop_px[1] - expected.keypoints_crop_px[1]).norm(), 1e-12);
  EXPECT_THROW(crop_keypoint_render(full, box, camera.intrinsics, keypoints, options, &got), Error);
}

TEST(KeypointCropRender, ShadowHandCropsDifferOnlyNextToEdges) {
  // The built-in hand at random joints: the crop rendered at 96x96 samples each crop pixel at its
  // own centre, the frame crop at the centre of the frame pixel containing it, at most 0.5 frame
  // px (< 0.5 crop px) away. So on a smooth surface the two read nearly the same depth, and a
  // large difference (or a pixel that is foreground in one only) can only sit where the frame
  // crop itself jumps between neighbours: at a silhouette or a depth discontinuity.
  RobotLoadOptions load;
  load.primitive_segments = 8;
  const RobotModel robot = load_robot_model(kShadowBuiltinSpec, load);
  std::vector<int> keypoint_links;
  for (const std::string& name : shadow_keypoint_link_names()) keypoint_links.push_back(robot.link_index(name));
  const Camera camera = frontal_robot_camera();
  DepthRendererOptions culled;
  culled.cull_back_faces = true;
  DepthRenderer frame_renderer(culled), crop_renderer(culled);
  const KeypointCropOptions options;
  std::mt19937_64 rng(11);
  LinkPoses T;
  int differing = 0, unexplained = 0, common = 0;
  double sum_abs = 0.0, centre_diff_max = 0.0;
  for (int f = 0; f < 12; ++f) {
    Eigen::VectorXd q(robot.num_dofs());
    for (int d = 0; d < robot.num_dofs(); ++d)
      q[d] = std::uniform_real_distribution<double>(robot.lower_limits()[d], robot.upper_limits()[d])(rng);
    forward_kinematics(robot, q, &T);
    const std::vector<MeshInstance> scene = robot_mesh_instances(robot, T, Eigen::Isometry3d::Identity());
    std::vector<Eigen::Vector2d> keypoints;
    for (int link : keypoint_links) keypoints.push_back(project_world_px(camera, T[size_t(link)].translation()));
    const CropBox box = keypoint_crop_box(keypoints, options.padding_px);
    ASSERT_GT(box.size_px, 96);  // the frame crop downsamples: a crop pixel is > 1 frame px

    const CropResult reference = crop_around_keypoints(frame_renderer.render_mm(camera, scene), keypoints, options);
    cv::Mat1f small;
    crop_renderer.render_mm(keypoint_crop_camera(camera, box, 96), scene, cv::Rect(0, 0, 96, 96), &small);
    CropResult got;
    crop_keypoint_render(small, box, camera.intrinsics, keypoints, options, &got);
    ASSERT_TRUE(reference.found && got.found);
    centre_diff_max = std::max(centre_diff_max, std::abs(got.window.centre_mm - reference.window.centre_mm));

    const cv::Mat1f& a = reference.image;
    for (int r = 0; r < 96; ++r)
      for (int c = 0; c < 96; ++c) {
        const bool fa = a(r, c) < 1.0f, fb = got.image(r, c) < 1.0f;
        const float diff = std::abs(a(r, c) - got.image(r, c));
        if (fa && fb) {
          ++common;
          sum_abs += diff;
        }
        // 0.02 = 2.5 mm: what 0.5 frame px moves the depth on surfaces up to ~75 deg from the ray.
        if (fa == fb && diff <= 0.02f) continue;
        ++differing;
        // An edge in the reference around (r, c): a neighbour of another foreground state or
        // more than 0.04 (5 mm) away.
        bool edge = false;
        for (int dr = -1; dr <= 1; ++dr)
          for (int dc = -1; dc <= 1; ++dc) {
            const int rr = std::clamp(r + dr, 0, 95), cc = std::clamp(c + dc, 0, 95);
            const bool fn = a(rr, cc) < 1.0f;
            if (fn != fa || (fa && std::abs(a(rr, cc) - a(r, c)) > 0.04f)) edge = true;
          }
        unexplained += !edge;
      }
  }
  std::printf("12 frames: %d common foreground px, mean |diff| %.4f, %d px differ (%d not next to "
              "an edge), max window centre |diff| %.3f mm\n", common, sum_abs / common, differing,
              unexplained, centre_diff_max);
  ASSERT_GT(common, 12 * 1500);
  EXPECT_LT(sum_abs / common, 0.005);  // mean |diff| on common foreground < 0.6 mm
  // The window centres: the same area's mean, sampled 96x96 instead of per frame pixel.
  EXPECT_LT(centre_diff_max, 1.0);
  EXPECT_LT(differing, 12 * 150);  // a few percent of the foreground, all at edges
  EXPECT_LE(unexplained, differing / 50) << "of " << differing << " differing pixels";
}

}  // namespace
}  // namespace transteleop
