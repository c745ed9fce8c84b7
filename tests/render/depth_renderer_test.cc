#include "render/depth_renderer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

#include "core/error.h"
#include "render/primitive_meshes.h"

namespace transteleop {
namespace {

// A quad (two triangles) with corners a, b, c, d in order.
TriangleMesh quad(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                  const Eigen::Vector3f& d) {
  TriangleMesh m;
  m.vertices = {a, b, c, d};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// Axis-aligned box centred at the origin of its frame, half extents h (12 triangles).
TriangleMesh box(const Eigen::Vector3f& h) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                            (i & 4) ? h.z() : -h.z());
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

Camera test_camera() {
  Camera camera;
  camera.intrinsics = {475.066, 475.066, 315.945, 245.287, 640, 480};
  return camera;
}

// The ray through pixel centre (u, v) in the camera frame, scaled to z = 1.
Eigen::Vector3d pixel_ray(const CameraIntrinsics& k, int u, int v) {
  return {(u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0};
}

// Camera-frame z of the nearest hit of the ray (origin 0, direction d) with a box of half extents h
// at T_camera_box (slab method in the box frame), or 0 for a miss.
double ray_box_z(const Eigen::Vector3d& d_camera, const Eigen::Isometry3d& T_camera_box,
                 const Eigen::Vector3d& h) {
  const Eigen::Isometry3d T_box_camera = T_camera_box.inverse();
  const Eigen::Vector3d o = T_box_camera.translation();
  const Eigen::Vector3d d = T_box_camera.linear() * d_camera;
  double t_near = -std::numeric_limits<double>::infinity(), t_far = -t_near;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (std::abs(o[i]) > h[i]) return 0.0;
      continue;
    }
    double t0 = (-h[i] - o[i]) / d[i], t1 = (h[i] - o[i]) / d[i];
    if (t0 > t1) std::swap(t0, t1);
    t_near = std::max(t_near, t0);
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_near <= 0.0) return 0.0;
  return t_near * d_camera.z();  // camera z of the hit point o + t d
}

TEST(DepthRendererTest, ReportsItsGl) {
  DepthRenderer renderer;
  EXPECT_FALSE(renderer.gl_version().empty());
  std::printf("OSMesa GL: %s / %s\n", renderer.gl_version().c_str(), renderer.gl_renderer().c_str());
}

TEST(DepthRendererTest, FrontoParallelPlaneAtOneMetreReads1000mm) {
  DepthRenderer renderer;
  Camera camera = test_camera();
  // Pose the camera somewhere in the world; the plane is 1 m in front of it, facing it.
  camera.T_world_camera = look_at({0.2, -0.4, 0.3}, {0.2, 0.6, 0.3}, {0, 0, 1});
  const Eigen::Isometry3f T_world_camera = camera.T_world_camera.cast<float>();
  const TriangleMesh plane = quad({-2, -2, 1}, {2, -2, 1}, {2, 2, 1}, {-2, 2, 1});
  const cv::Mat1f depth = renderer.render_mm(camera, {{&plane, T_world_camera}});
  ASSERT_EQ(depth.rows, 480);
  ASSERT_EQ(depth.cols, 640);
  double max_error_mm = 0.0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u)
      max_error_mm = std::max<double>(max_error_mm, std::abs(depth(v, u) - 1000.0));
  std::printf("plane at 1 m: max |depth - 1000 mm| = %.6f mm\n", max_error_mm);
  EXPECT_LT(max_error_mm, 0.1);
}

TEST(DepthRendererTest, TiltedPlaneMatchesAnalyticDepthPerPixel) {
  DepthRenderer renderer;
  const Camera camera = test_camera();
  // A plane through (0, 0, 0.8) with normal n, large enough that some of its corners lie behind
  // the camera (exercises near-plane clipping of the colour-carried depth).
  const Eigen::Vector3d p0(0.0, 0.0, 0.8);
  const Eigen::Vector3d n = Eigen::Vector3d(0.4, -0.3, -1.0).normalized();
  const Eigen::Vector3d e1 = n.cross(Eigen::Vector3d::UnitX()).normalized();
  const Eigen::Vector3d e2 = n.cross(e1);
  const double s = 3.0;
  auto corner = [&](double a, double b) { return Eigen::Vector3f((p0 + s * a * e1 + s * b * e2).cast<float>()); };
  const TriangleMesh plane = quad(corner(-1, -1), corner(1, -1), corner(1, 1), corner(-1, 1));
  double min_corner_z = 1e9;
  for (const auto& v : plane.vertices) min_corner_z = std::min<double>(min_corner_z, v.z());
  ASSERT_LT(min_corner_z, 0.0);
  const cv::Mat1f depth = renderer.render_mm(camera, {{&plane, Eigen::Isometry3f::Identity()}});
  double max_error_mm = 0.0;
  int compared = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) {
      const Eigen::Vector3d d = pixel_ray(camera.intrinsics, u, v);
      const double z_m = n.dot(p0) / n.dot(d);  // t with d.z = 1, so z = t
      if (z_m <= 0.0 || z_m > 10.0) continue;
      max_error_mm = std::max<double>(max_error_mm, std::abs(depth(v, u) - 1000.0 * z_m));
      ++compared;
    }
  std::printf("tilted plane: max error %.6f mm over %d px\n", max_error_mm, compared);
  EXPECT_EQ(compared, 640 * 480);
  EXPECT_LT(max_error_mm, 0.05);
}

TEST(DepthRendererTest, BoxSilhouetteAndDepthMatchRayCasting) {
  DepthRenderer renderer;
  const Camera camera = test_camera();
  const Eigen::Vector3d h(0.05, 0.08, 0.03);
  Eigen::Isometry3d T_camera_box = Eigen::Isometry3d::Identity();
  T_camera_box.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                           Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitY()) *
                           Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                              .toRotationMatrix();
  T_camera_box.translation() = Eigen::Vector3d(0.03, -0.02, 0.5);
  const TriangleMesh mesh = box(h.cast<float>());
  const cv::Mat1f depth = renderer.render_mm(camera, {{&mesh, T_camera_box.cast<float>()}});

  cv::Mat1f expected(depth.size(), 0.0f);
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u)
      expected(v, u) = static_cast<float>(1000.0 * ray_box_z(pixel_ray(camera.intrinsics, u, v), T_camera_box, h));
  int hits = 0, mismatches = 0, mismatches_off_edge = 0;
  double max_error_mm = 0.0;
  for (int v = 1; v + 1 < depth.rows; ++v)
    for (int u = 1; u + 1 < depth.cols; ++u) {
      const bool hit = expected(v, u) > 0, drawn = depth(v, u) > 0;
      hits += hit;
      // A pixel on the silhouette edge: some 8-neighbour differs in the analytic mask.
      bool edge = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du) edge |= (expected(v + dv, u + du) > 0) != hit;
      if (hit != drawn) {
        ++mismatches;
        mismatches_off_edge += !edge;
      } else if (hit && !edge) {
        // Interior: the depth may jump between faces only along a crease; compare where the
        // analytic depth is smooth around the pixel.
        max_error_mm = std::max<double>(max_error_mm, std::abs(depth(v, u) - expected(v, u)));
      }
    }
  std::printf("box: %d hit px, %d silhouette mismatches (all within 1 px of the edge: %s), max depth "
              "error %.5f mm\n", hits, mismatches, mismatches_off_edge == 0 ? "yes" : "no", max_error_mm);
  EXPECT_GT(hits, 2000);
  EXPECT_EQ(mismatches_off_edge, 0);
  EXPECT_LT(mismatches, hits / 50);
  EXPECT_LT(max_error_mm, 0.05);
  // Background is exactly 0: corners of the image.
  EXPECT_EQ(depth(0, 0), 0.0f);
  EXPECT_EQ(depth(479, 639), 0.0f);
}

TEST(DepthRendererTest, PointProjectingToAPixelLandsInThatPixel) {
  // A tiny square of 0.2 px around the projection of a point at a non-integer pixel position.
  DepthRenderer renderer;
  const Camera camera = test_camera();
  const double z = 0.6;
  for (const Eigen::Vector2d& target_uv : {Eigen::Vector2d(100.3, 200.7), Eigen::Vector2d(400.0, 50.0),
                                           Eigen::Vector2d(315.945, 245.287)}) {
    const double half_m = 0.2 / camera.intrinsics.fx_px * z * 0.5;
    const Eigen::Vector3d c = unproject_m(camera.intrinsics, {std::round(target_uv.x()), std::round(target_uv.y())}, z);
    const TriangleMesh sq = quad((c + Eigen::Vector3d(-half_m, -half_m, 0)).cast<float>(),
                                 (c + Eigen::Vector3d(half_m, -half_m, 0)).cast<float>(),
                                 (c + Eigen::Vector3d(half_m, half_m, 0)).cast<float>(),
                                 (c + Eigen::Vector3d(-half_m, half_m, 0)).cast<float>());
    const cv::Mat1f depth = renderer.render_mm(camera, {{&sq, Eigen::Isometry3f::Identity()}});
    EXPECT_EQ(cv::countNonZero(depth), 1);
    EXPECT_NEAR(depth(static_cast<int>(std::round(target_uv.y())), static_cast<int>(std::round(target_uv.x()))),
                600.0, 0.01);
  }
}

TEST(DepthRendererTest, EmptySceneIsAllBackground) {
  DepthRenderer renderer;
  const cv::Mat1f depth = renderer.render_mm(test_camera(), {});
  EXPECT_EQ(depth.rows, 480);
  EXPECT_EQ(cv::countNonZero(depth), 0);
  const TriangleMesh empty;
  EXPECT_EQ(cv::countNonZero(renderer.render_mm(test_camera(), {{&empty, Eigen::Isometry3f::Identity()}})), 0);
  // Geometry entirely behind the camera is background too.
  const TriangleMesh behind = quad({-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1});
  EXPECT_EQ(cv::countNonZero(renderer.render_mm(test_camera(), {{&behind, Eigen::Isometry3f::Identity()}})), 0);
}

// Two boxes and a floor: a scene with occlusion and many edges.
struct Scene {
  TriangleMesh floor_mesh = quad({-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0});
  TriangleMesh box_a = box({0.05f, 0.04f, 0.06f});
  TriangleMesh box_b = box({0.02f, 0.09f, 0.03f});
  std::vector<MeshInstance> instances(double phase) const {
    Eigen::Isometry3f A = Eigen::Isometry3f::Identity(), B = Eigen::Isometry3f::Identity();
    A.translation() = Eigen::Vector3f(0.05f * std::cos(phase), 0.0f, 0.06f);
    A.linear() = Eigen::AngleAxisf(static_cast<float>(phase), Eigen::Vector3f::UnitZ()).toRotationMatrix();
    B.translation() = Eigen::Vector3f(-0.06f, 0.03f * std::sin(phase), 0.1f);
    B.linear() = Eigen::AngleAxisf(0.4f, Eigen::Vector3f(1, 1, 0).normalized()).toRotationMatrix();
    return {{&floor_mesh, Eigen::Isometry3f::Identity()}, {&box_a, A}, {&box_b, B}};
  }
};

Camera scene_camera() {
  Camera camera = test_camera();
  camera.T_world_camera = look_at({0.3, -0.35, 0.3}, {0, 0, 0.05}, {0, 0, 1});
  return camera;
}

TEST(DepthRendererTest, WindowEqualsFullFrameInsideTheWindow) {
  DepthRenderer renderer;
  const Scene scene;
  const Camera camera = scene_camera();
  const cv::Mat1f full = renderer.render_mm(camera, scene.instances(0.3));
  ASSERT_GT(cv::countNonZero(full), 10000);
  for (const cv::Rect roi : {cv::Rect(0, 0, 640, 480), cv::Rect(200, 150, 96, 96), cv::Rect(0, 0, 1, 1),
                             cv::Rect(517, 333, 123, 147), cv::Rect(13, 401, 300, 79),
                             cv::Rect(250, 100, 320, 320)}) {
    cv::Mat1f window;
    renderer.render_mm(camera, scene.instances(0.3), roi, &window);
    ASSERT_EQ(window.size(), roi.size());
    int differing = 0, flipped = 0;
    double max_diff_mm = 0.0;
    for (int r = 0; r < roi.height; ++r)
      for (int c = 0; c < roi.width; ++c) {
        const float a = window(r, c), b = full(roi.y + r, roi.x + c);
        differing += a != b;
        if (std::abs(a - b) > 1e-3f) ++flipped;
        else max_diff_mm = std::max(max_diff_mm, static_cast<double>(std::abs(a - b)));
      }
    std::printf("window %dx%d at (%d, %d): %d px differ, %d by > 1e-3 mm, max other |diff| %.6f mm\n",
                roi.width, roi.height, roi.x, roi.y, differing, flipped, max_diff_mm);
    EXPECT_EQ(differing, 0);
  }
  // Rendering the full frame again after windows gives the same bytes (no state leaks).
  const cv::Mat1f again = renderer.render_mm(camera, scene.instances(0.3));
  EXPECT_EQ(cv::countNonZero(again != full), 0);
}

TEST(DepthRendererTest, TwoThreadsRenderConcurrentlyLikeOne) {
  const Scene scene;
  const Camera camera = scene_camera();
  const int frames = 12;
  std::vector<cv::Mat1f> reference(frames);
  {
    DepthRenderer renderer;
    for (int i = 0; i < frames; ++i) reference[i] = renderer.render_mm(camera, scene.instances(0.25 * i));
  }
  std::vector<cv::Mat1f> results(frames);
  auto worker = [&](int first) {
    DepthRenderer renderer;  // one context per thread
    for (int i = first; i < frames; i += 2) {
      // A window render in between to vary the framebuffer use.
      cv::Mat1f window;
      renderer.render_mm(camera, scene.instances(0.1 * i), cv::Rect(100, 100, 200, 150), &window);
      results[i] = renderer.render_mm(camera, scene.instances(0.25 * i));
    }
  };
  std::thread t0(worker, 0), t1(worker, 1);
  t0.join();
  t1.join();
  for (int i = 0; i < frames; ++i) {
    ASSERT_EQ(results[i].size(), reference[i].size());
    EXPECT_EQ(cv::countNonZero(results[i] != reference[i]), 0) << "frame " << i;
  }
}

TEST(DepthRendererTest, RenderersOnOneThreadDoNotInterfere) {
  const Scene scene;
  const Camera camera = scene_camera();
  DepthRenderer a, b;
  const cv::Mat1f a0 = a.render_mm(camera, scene.instances(0.0));
  const cv::Mat1f b0 = b.render_mm(camera, scene.instances(1.0));
  const cv::Mat1f a1 = a.render_mm(camera, scene.instances(0.0));
  EXPECT_EQ(cv::countNonZero(a0 != a1), 0);
  EXPECT_GT(cv::countNonZero(a0 != b0), 100);
  DepthRenderer moved = std::move(a);
  EXPECT_EQ(cv::countNonZero(moved.render_mm(camera, scene.instances(0.0)) != a0), 0);
}

TEST(DepthRendererTest, BackFaceCullingGivesTheSameImageForClosedMeshes) {
  DepthRendererOptions culling;
  culling.cull_back_faces = true;
  DepthRenderer plain, culled(culling);
  const TriangleMesh sphere = make_sphere_mesh(0.05, 32, 16);
  const TriangleMesh capsule = make_capsule_mesh(0.02, 0.1, 16, 4);
  const TriangleMesh cube = make_box_mesh({0.06, 0.03, 0.08});
  const Camera camera = scene_camera();
  for (int i = 0; i < 6; ++i) {
    Eigen::Isometry3f A = Eigen::Isometry3f::Identity(), B = A, C = A;
    A.translation() = Eigen::Vector3f(0.02f * i, 0.0f, 0.08f);
    B.linear() = Eigen::AngleAxisf(0.5f * i, Eigen::Vector3f(1, 0.3f, 0).normalized()).toRotationMatrix();
    B.translation() = Eigen::Vector3f(-0.05f, 0.04f, 0.1f);
    C.linear() = Eigen::AngleAxisf(0.7f * i, Eigen::Vector3f(0, 0.2f, 1).normalized()).toRotationMatrix();
    C.translation() = Eigen::Vector3f(0.04f, -0.05f, 0.05f);
    const std::vector<MeshInstance> scene = {{&sphere, A}, {&capsule, B}, {&cube, C}};
    const cv::Mat1f a = plain.render_mm(camera, scene), b = culled.render_mm(camera, scene);
    ASSERT_GT(cv::countNonZero(a), 3000);
    // Same silhouette; values equal except where a front and a back face meet edge-on at the
    // silhouette and both cover the pixel centre: there the plain render may keep the back face,
    // nearer by float rounding only.
    EXPECT_EQ(cv::countNonZero((a > 0) != (b > 0)), 0) << "pose " << i;
    double max_diff_mm = 0.0;
    cv::minMaxLoc(cv::abs(a - b), nullptr, &max_diff_mm);
    EXPECT_LT(max_diff_mm, 0.01) << "pose " << i;
    EXPECT_LT(cv::countNonZero(a != b), 5) << "pose " << i;
  }
  // Culling is real: an inside-out box (reversed winding) disappears.
  TriangleMesh inside_out = cube;
  for (Eigen::Vector3i& t : inside_out.triangles) std::swap(t[1], t[2]);
  Eigen::Isometry3f T = Eigen::Isometry3f::Identity();
  T.translation() = Eigen::Vector3f(0, 0, 0.05f);
  const cv::Mat1f shown = plain.render_mm(camera, {{&inside_out, T}});
  const cv::Mat1f culled_away = culled.render_mm(camera, {{&inside_out, T}});
  EXPECT_GT(cv::countNonZero(shown), 1000);
  // Only its far (inner) faces face the camera now: they are drawn, farther than the true front.
  EXPECT_GT(cv::sum(culled_away)[0] / std::max(1, cv::countNonZero(culled_away)),
            cv::sum(shown)[0] / std::max(1, cv::countNonZero(shown)) + 1.0);
}

TEST(DepthRendererTest, BadInputIsAnErrorNotACrash) {
  DepthRenderer renderer;
  Camera camera = test_camera();
  const TriangleMesh plane = quad({-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1});
  camera.intrinsics.fx_px = 0.0;
  EXPECT_THROW(renderer.render_mm(camera, {{&plane, Eigen::Isometry3f::Identity()}}), Error);
  camera = test_camera();
  camera.intrinsics.width_px = 0;
  EXPECT_THROW(renderer.render_mm(camera, {}), Error);
  camera = test_camera();
  cv::Mat1f out;
  EXPECT_THROW(renderer.render_mm(camera, {}, cv::Rect(600, 0, 100, 10), &out), Error);
  EXPECT_THROW(renderer.render_mm(camera, {}, cv::Rect(0, 0, 0, 10), &out), Error);
  EXPECT_THROW(renderer.render_mm(camera, {{nullptr, Eigen::Isometry3f::Identity()}}), Error);
  TriangleMesh broken = plane;
  broken.triangles.push_back({0, 1, 4});
  try {
    renderer.render_mm(camera, {{&broken, Eigen::Isometry3f::Identity()}});
    ADD_FAILURE() << "expected an Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 2"), std::string::npos) << e.what();
  }
  TriangleMesh nan_mesh = plane;
  nan_mesh.vertices[1].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(renderer.render_mm(camera, {{&nan_mesh, Eigen::Isometry3f::Identity()}}), Error);
  DepthRendererOptions bad;
  bad.min_depth_m = 0.0;
  EXPECT_THROW(DepthRenderer{bad}, Error);
  // The renderer still works after the errors.
  EXPECT_EQ(cv::countNonZero(renderer.render_mm(camera, {{&plane, Eigen::Isometry3f::Identity()}})), 640 * 480);
}

TEST(DepthRendererTest, U16ConversionRoundsAndKeepsBackground) {
  cv::Mat1f mm(1, 6);
  mm << 0.0f, 499.4f, 499.6f, 70000.0f, -5.0f, std::numeric_limits<float>::quiet_NaN();
  const cv::Mat_<uint16_t> u16 = depth_mm_to_u16(mm);
  EXPECT_EQ(u16(0, 0), 0);
  EXPECT_EQ(u16(0, 1), 499);
  EXPECT_EQ(u16(0, 2), 500);
  EXPECT_EQ(u16(0, 3), 65535);
  EXPECT_EQ(u16(0, 4), 0);
  EXPECT_EQ(u16(0, 5), 0);
  EXPECT_EQ(depth_u16_to_mm(u16)(0, 2), 500.0f);
}

}  // namespace
}  // namespace transteleop
