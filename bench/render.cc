// Rendering + cropping speed of dataset pairs: robot-hand frames (built-in Shadow hand, seeded
// random joints, frontal camera, keypoint crop) and human-hand frames (WebXR hand, seeded random
// poses, forearm SR300 camera, sensor noise, hand crop), one DepthRenderer per thread, at 1 and 2
// threads, full-frame renders against window renders (only the region the crop can read).
//   bench_render [runs=5] [pairs_per_thread=200] [robot_primitive_segments=24] [cull_back_faces=1]
// Prints the median over the runs of the wall-clock rate and of the thread CPU time per frame (the
// work itself, which on a loaded machine the wall clock does not show; with LP_NUM_THREADS=0 all
// rasterization runs on the calling thread, so its CPU time is the whole cost). llvmpipe's own rasterizer threads: set LP_NUM_THREADS in the
// environment to override the renderer's default (0: rasterize in the calling thread).
//
// Window renders and full-frame renders give bit-identical crops (checked below on every frame of
// a warm-up pass): the renderer's windows are bit-identical to the full frame, the window holds
// every pixel the crop reads that is not background, and the crops treat everything outside the
// window as background (hand_crop.h, sensor_noise.h).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <thread>
#include <time.h>
#include <vector>

#include "render/camera.h"
#include "render/depth_renderer.h"
#include "render/error.h"
#include "render/hand_crop.h"
#include "render/human_hand_skinning.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"
#include "render/sensor_noise.h"
#include "render/shadow_builtin.h"

using namespace transteleop;

namespace {

RobotLoadOptions robot_options(int segments) {
  RobotLoadOptions options;
  options.primitive_segments = segments;
  return options;
}

struct Models {
  explicit Models(int segments) : robot(load_robot_model("builtin:shadow_e_right", robot_options(segments))) {
    for (const std::string& name : shadow_keypoint_link_names())
      keypoint_links.push_back(robot.link_index(name));
  }
  RobotModel robot;
  HumanHandModel hand = HumanHandModel::load(default_human_hand_path(HandSide::kRight), HandSide::kRight);
  std::vector<int> keypoint_links;
  Camera robot_camera = frontal_robot_camera();
  SensorNoiseOptions noise;
  HandCropOptions hand_crop;
  KeypointCropOptions keypoint_crop;
};

double thread_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

DepthRendererOptions renderer_options(bool cull) {
  DepthRendererOptions options;
  options.cull_back_faces = cull;
  return options;
}

// One worker's reusable state: its renderer and buffers.
struct Worker {
  explicit Worker(bool cull) : renderer(renderer_options(cull)) {}
  DepthRenderer renderer;
  LinkPoses T_root_link;
  std::vector<MeshInstance> robot_instances;
  PosedHand posed;
  cv::Mat1f depth_mm;
  CropResult robot_crop, human_crop;
  CropScratch scratch;
  std::vector<Eigen::Vector2d> keypoints_px;
};

Eigen::VectorXd random_q(const RobotModel& robot, std::mt19937_64* rng) {
  Eigen::VectorXd q(robot.num_dofs());
  for (int d = 0; d < robot.num_dofs(); ++d)
    q[d] = std::uniform_real_distribution<double>(robot.lower_limits()[d], robot.upper_limits()[d])(*rng);
  return q;
}

HandPose random_pose(std::mt19937_64* rng) {
  HandPose pose;
  for (int i = 0; i < kNumHandDofs; ++i) {
    const AngleRange r = hand_dof_limits(static_cast<HandDof>(i));
    pose.angles_rad[i] = std::uniform_real_distribution<double>(r.lower_rad, r.upper_rad)(*rng);
  }
  pose.scale = std::uniform_real_distribution<double>(kMinHandScale, kMaxHandScale)(*rng);
  return pose;
}

// The pixel window that holds every pixel of the projected vertices' bounds plus `margin`,
// clipped to the frame. All vertices must be in front of the camera (then every triangle's
// pixels lie inside the bounds of its vertices' projections).
cv::Rect vertex_window(const Camera& camera, const std::vector<Eigen::Vector3f>& vertices_world,
                       int margin) {
  const Eigen::Isometry3f T_camera_world = camera.T_world_camera.inverse().cast<float>();
  const CameraIntrinsics& k = camera.intrinsics;
  float u_min = 1e9f, u_max = -1e9f, v_min = 1e9f, v_max = -1e9f;
  for (const Eigen::Vector3f& v : vertices_world) {
    const Eigen::Vector3f p = T_camera_world * v;
    TT_CHECK(p.z() > 0.0f, "bench: a hand vertex is behind the camera");
    const float u = static_cast<float>(k.fx_px) * p.x() / p.z() + static_cast<float>(k.cx_px);
    const float w = static_cast<float>(k.fy_px) * p.y() / p.z() + static_cast<float>(k.cy_px);
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, w);
    v_max = std::max(v_max, w);
  }
  const cv::Point tl(static_cast<int>(std::floor(u_min)) - margin, static_cast<int>(std::floor(v_min)) - margin);
  const cv::Point br(static_cast<int>(std::ceil(u_max)) + margin + 1, static_cast<int>(std::ceil(v_max)) + margin + 1);
  return cv::Rect(tl, br) & cv::Rect(0, 0, k.width_px, k.height_px);
}

// Robot frame: FK, instances, keypoints projected, box -> window, render, keypoint crop.
void robot_frame(const Models& m, Worker* w, const Eigen::VectorXd& q, bool windowed) {
  forward_kinematics(m.robot, q, &w->T_root_link);
  robot_mesh_instances(m.robot, w->T_root_link, Eigen::Isometry3d::Identity(), &w->robot_instances);
  w->keypoints_px.clear();
  for (int link : m.keypoint_links)
    w->keypoints_px.push_back(project_world_px(m.robot_camera, w->T_root_link[link].translation()));
  const CameraIntrinsics& k = m.robot_camera.intrinsics;
  cv::Rect window(0, 0, k.width_px, k.height_px);
  if (windowed) {
    const CropBox box = keypoint_crop_box(w->keypoints_px, m.keypoint_crop.padding_px);
    window &= cv::Rect(box.x_px, box.y_px, box.size_px, box.size_px);
  }
  w->renderer.render_mm(m.robot_camera, w->robot_instances, window, &w->depth_mm);
  crop_around_keypoints(w->depth_mm, window.tl(), w->keypoints_px, m.keypoint_crop, &w->robot_crop);
}

// Human frame: skinning, window from the mesh, render, noise, hand crop.
void human_frame(const Models& m, Worker* w, const HandPose& pose, uint64_t noise_seed, bool windowed) {
  pose_human_hand(m.hand, pose, &w->posed);
  const Camera camera = forearm_human_camera(pose.T_world_wrist);
  cv::Rect window(0, 0, camera.intrinsics.width_px, camera.intrinsics.height_px);
  // Margin 3: the noise model's edge band (2) and normal estimate look one pixel further.
  if (windowed) window = vertex_window(camera, w->posed.mesh.vertices, 3);
  w->renderer.render_mm(camera, {{&w->posed.mesh, Eigen::Isometry3f::Identity()}}, window, &w->depth_mm);
  apply_sensor_noise(m.noise, camera.intrinsics, window.tl(), noise_seed, &w->depth_mm);
  crop_hand(w->depth_mm, window.tl(), m.hand_crop, &w->human_crop, &w->scratch);
}

bool same_crop(const CropResult& a, const CropResult& b) {
  return a.found == b.found && a.image.size() == b.image.size() &&
         std::memcmp(a.image.data, b.image.data, a.image.total() * sizeof(float)) == 0 &&
         a.window.centre_mm == b.window.centre_mm && a.geometry.box.x_px == b.geometry.box.x_px &&
         a.geometry.box.y_px == b.geometry.box.y_px && a.geometry.box.size_px == b.geometry.box.size_px;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

enum class Kind { kRobot, kHuman, kPair };

struct Rate {
  double per_s = 0.0;        // wall clock, all threads together
  double cpu_ms_each = 0.0;  // thread CPU time per frame (or pair)
};

// `threads` workers each doing `per_thread` frames of `kind`.
Rate run(const Models& m, std::vector<Worker>* workers, int threads, int per_thread, Kind kind,
         bool windowed, uint64_t seed) {
  std::vector<double> cpu_s(threads, 0.0);
  auto body = [&](int t) {
    Worker& w = (*workers)[t];
    std::mt19937_64 rng(seed + 1000 * t);
    const double start = thread_cpu_s();
    for (int i = 0; i < per_thread; ++i) {
      if (kind != Kind::kHuman) robot_frame(m, &w, random_q(m.robot, &rng), windowed);
      if (kind != Kind::kRobot) human_frame(m, &w, random_pose(&rng), rng(), windowed);
    }
    cpu_s[t] = thread_cpu_s() - start;
  };
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(body, t);
  for (std::thread& th : pool) th.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double cpu_total = 0.0;
  for (double c : cpu_s) cpu_total += c;
  return {threads * per_thread / seconds, 1e3 * cpu_total / (threads * per_thread)};
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const int per_thread = argc > 2 ? std::max(1, std::atoi(argv[2])) : 200;
  const int segments = argc > 3 ? std::max(3, std::atoi(argv[3])) : 24;
  const bool cull = argc > 4 ? std::atoi(argv[4]) != 0 : true;
  try {
    const Models m(segments);
    std::vector<Worker> workers;
    workers.emplace_back(cull);
    workers.emplace_back(cull);
    size_t robot_triangles = 0;
    {
      LinkPoses T;
      forward_kinematics(m.robot, Eigen::VectorXd::Zero(m.robot.num_dofs()), &T);
      for (const MeshInstance& i : robot_mesh_instances(m.robot, T, Eigen::Isometry3d::Identity()))
        robot_triangles += i.mesh->triangles.size();
    }
    const char* lp = std::getenv("LP_NUM_THREADS");
    std::printf("bench_render: %s / %s, LP_NUM_THREADS=%s, hardware threads %u\n",
                workers[0].renderer.gl_version().c_str(), workers[0].renderer.gl_renderer().c_str(),
                lp ? lp : "(unset)", std::thread::hardware_concurrency());
    std::printf("robot: %zu triangles (built-in Shadow hand, primitive_segments %d), human: %zu "
                "triangles (WebXR hand), back-face culling %s\n", robot_triangles, segments,
                m.hand.bind_mesh().triangles.size(), cull ? "on" : "off");
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) > 0) std::printf("load average at start: %.2f\n", load[0]);

    // Equivalence check: window renders crop exactly like full frames.
    {
      std::mt19937_64 rng(99);
      Worker& w = workers[0];
      int identical = 0, total = 0;
      double robot_window_px = 0, human_window_px = 0;
      for (int i = 0; i < 50; ++i) {
        const Eigen::VectorXd q = random_q(m.robot, &rng);
        const HandPose pose = random_pose(&rng);
        const uint64_t noise_seed = rng();
        robot_frame(m, &w, q, false);
        const CropResult robot_full = w.robot_crop;
        robot_frame(m, &w, q, true);
        robot_window_px += static_cast<double>(w.depth_mm.total());
        identical += same_crop(robot_full, w.robot_crop);
        human_frame(m, &w, pose, noise_seed, false);
        const CropResult human_full = w.human_crop;
        human_frame(m, &w, pose, noise_seed, true);
        human_window_px += static_cast<double>(w.depth_mm.total());
        identical += same_crop(human_full, w.human_crop);
        total += 2;
      }
      std::printf("window vs full-frame crops: %d of %d identical (mean window: robot %.0f px, "
                  "human %.0f px, of %d)\n", identical, total, robot_window_px / 50,
                  human_window_px / 50, 640 * 480);
      if (identical != total) std::printf("WARNING: window crops differ from full-frame crops\n");
    }
    if (cull) {
      // Culling against no culling on the same frames: silhouette (foreground mask) and values.
      Worker plain(false);
      std::mt19937_64 rng(98);
      int mask_differences = 0, value_differences = 0;
      double max_diff_mm = 0.0;
      for (int i = 0; i < 50; ++i) {
        const Eigen::VectorXd q = random_q(m.robot, &rng);
        const HandPose pose = random_pose(&rng);
        for (int which = 0; which < 2; ++which) {
          cv::Mat1f a, b;
          if (which == 0) {
            robot_frame(m, &plain, q, false);
            a = plain.depth_mm.clone();
            robot_frame(m, &workers[0], q, false);
            b = workers[0].depth_mm;
          } else {
            const Camera camera = forearm_human_camera(pose.T_world_wrist);
            pose_human_hand(m.hand, pose, &plain.posed);
            a = plain.renderer.render_mm(camera, {{&plain.posed.mesh, Eigen::Isometry3f::Identity()}});
            b = workers[0].renderer.render_mm(camera, {{&plain.posed.mesh, Eigen::Isometry3f::Identity()}});
          }
          mask_differences += cv::countNonZero((a > 0) != (b > 0));
          value_differences += cv::countNonZero(a != b);
          double d = 0.0;
          cv::minMaxLoc(cv::abs(a - b), nullptr, &d, nullptr, nullptr, (a > 0) & (b > 0));
          max_diff_mm = std::max(max_diff_mm, d);
        }
      }
      std::printf("culled vs plain renders (100 full frames): %d silhouette px differ, %d px differ in "
                  "value, max |diff| on common pixels %.4f mm\n", mask_differences, value_differences,
                  max_diff_mm);
    }

    std::printf("median of %d runs, %d frames per thread per run; wall-clock frames/s | thread CPU "
                "ms per frame:\n", runs, per_thread);
    std::printf("%-7s %-7s %20s %20s %20s\n", "render", "threads", "robot", "human+noise", "pair");
    double pair_cpu_ms_window = 0.0;
    for (bool windowed : {false, true}) {
      for (int threads : {1, 2}) {
        std::vector<double> robot, human, pairs, robot_cpu, human_cpu, pair_cpu;
        for (int r = 0; r < runs; ++r) {
          const int n = windowed ? per_thread : std::max(1, per_thread / 4);
          const Rate a = run(m, &workers, threads, n, Kind::kRobot, windowed, 17 + r);
          const Rate b = run(m, &workers, threads, n, Kind::kHuman, windowed, 23 + r);
          const Rate c = run(m, &workers, threads, n, Kind::kPair, windowed, 31 + r);
          robot.push_back(a.per_s);
          robot_cpu.push_back(a.cpu_ms_each);
          human.push_back(b.per_s);
          human_cpu.push_back(b.cpu_ms_each);
          pairs.push_back(c.per_s);
          pair_cpu.push_back(c.cpu_ms_each);
        }
        std::printf("%-7s %-7d %9.0f | %6.3f ms %9.0f | %6.3f ms %9.0f | %6.3f ms\n",
                    windowed ? "window" : "full", threads, median(robot), median(robot_cpu),
                    median(human), median(human_cpu), median(pairs), median(pair_cpu));
        if (windowed && threads == 2) pair_cpu_ms_window = median(pair_cpu);
      }
    }
    std::printf("window pairs on 2 otherwise idle cores (2 x 1000 / CPU ms per pair): ~%.0f pairs/s\n",
                2000.0 / pair_cpu_ms_window);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
