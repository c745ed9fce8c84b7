// Rendering + cropping speed of dataset pairs: robot-hand frames (built-in Shadow hand, seeded
// random joints, frontal camera, keypoint crop) and human-hand frames (WebXR hand, seeded random
// poses, forearm SR300 camera, sensor noise, hand crop), one robot and one human DepthRenderer per
// thread (as the dataset generator; both cull back faces unless cull_back_faces=0), at 1 and 2
// threads, in three modes:
//   full    both hands rendered at sensor resolution, full frame;
//   window  only the region the crop can read, at sensor resolution: the robot's keypoint box, the
//           human's projected mesh plus 3 px; crops bit-identical to the full frame (checked);
//   crop    the robot rendered directly at crop resolution (render/hand_crop.h
//           keypoint_crop_camera + crop_keypoint_render, the dataset's default), the human as in
//           window (its crop must see the sensor-resolution frame); the robot crop differs from
//           the full-frame crop only by where a crop pixel samples (measured below).
//   bench_render [runs=5] [pairs_per_thread=200] [robot_primitive_segments=8] [cull_back_faces=1]
// Prints the median over the runs of the wall-clock rate and of the thread CPU time per frame (the
// work itself, which on a loaded machine the wall clock does not show; with LP_NUM_THREADS=0 all
// rasterization runs on the calling thread, so its CPU time is the whole cost), and the CPU time
// per stage. llvmpipe's own rasterizer threads: set LP_NUM_THREADS in the environment to override
// the renderer's default (0: rasterize in the calling thread).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <thread>
#include <time.h>
#include <vector>

#include "core/error.h"
#include "render/camera.h"
#include "render/depth_renderer.h"
#include "render/hand_crop.h"
#include "render/human_hand_skinning.h"
#include "render/keypoint_crop.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"
#include "render/sensor_noise.h"
#include "render/shadow_builtin.h"

using namespace transteleop;

namespace {

constexpr int kDefaultSegments = 8;  // dataset/robot_view.h RobotRenderOptions

RobotLoadOptions robot_options(int segments) {
  RobotLoadOptions options;
  options.primitive_segments = segments;
  return options;
}

struct Models {
  explicit Models(int segments) : robot(load_robot_model("builtin:shadow_e_right", robot_options(segments))),
                                  robot_fine(load_robot_model("builtin:shadow_e_right", robot_options(24))) {
    for (const std::string& name : shadow_keypoint_link_names())
      keypoint_links.push_back(robot.link_index(name));
  }
  RobotModel robot;
  RobotModel robot_fine;  // the model's default tessellation, for the image comparison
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

enum class Mode { kFull, kWindow, kCrop };
const char* mode_name(Mode mode) { return mode == Mode::kFull ? "full" : mode == Mode::kWindow ? "window" : "crop"; }

// One worker's reusable state: its renderers and buffers.
struct Worker {
  explicit Worker(bool cull) : renderer(renderer_options(cull)), human_renderer(renderer_options(cull)) {}
  DepthRenderer renderer;        // the robot
  DepthRenderer human_renderer;  // the human hand (open at the wrist, culled as the dataset's
                                 // human.cull_back_faces does: the camera never sees into it)
  LinkPoses T_root_link;
  std::vector<MeshInstance> robot_instances;
  PosedHand posed;
  cv::Mat1f depth_mm;
  CropResult robot_crop, human_crop;
  CropScratch scratch;
  std::vector<Eigen::Vector2d> keypoints_px;
  // Thread CPU seconds per stage, summed over frames: robot pose (FK, instances, keypoints),
  // robot render, robot crop, human pose (skinning), human render, noise, human crop.
  double stage_s[7] = {0, 0, 0, 0, 0, 0, 0};
};
const char* const kStageNames[7] = {"robot pose", "robot render", "robot crop", "human pose",
                                    "human render", "sensor noise", "human crop"};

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

// Robot frame: FK, instances, keypoints projected, box -> window or crop camera, render, crop.
void robot_frame(const Models& m, const RobotModel& robot, Worker* w, const Eigen::VectorXd& q, Mode mode) {
  double t = thread_cpu_s(), t1;
  forward_kinematics(robot, q, &w->T_root_link);
  robot_mesh_instances(robot, w->T_root_link, Eigen::Isometry3d::Identity(), &w->robot_instances);
  w->keypoints_px.clear();
  for (int link : m.keypoint_links)
    w->keypoints_px.push_back(project_world_px(m.robot_camera, w->T_root_link[link].translation()));
  const CameraIntrinsics& k = m.robot_camera.intrinsics;
  const CropBox box = keypoint_crop_box(w->keypoints_px, m.keypoint_crop.padding_px);
  cv::Rect window(0, 0, k.width_px, k.height_px);
  if (mode == Mode::kWindow) window &= cv::Rect(box.x_px, box.y_px, box.size_px, box.size_px);
  w->stage_s[0] += (t1 = thread_cpu_s()) - t;
  const int n = m.keypoint_crop.output_size_px;
  if (mode == Mode::kCrop) {
    w->renderer.render_mm(keypoint_crop_camera(m.robot_camera, box, n), w->robot_instances,
                          cv::Rect(0, 0, n, n), &w->depth_mm);
  } else {
    w->renderer.render_mm(m.robot_camera, w->robot_instances, window, &w->depth_mm);
  }
  w->stage_s[1] += (t = thread_cpu_s()) - t1;
  if (mode == Mode::kCrop) {
    crop_keypoint_render(w->depth_mm, box, k, w->keypoints_px, m.keypoint_crop, &w->robot_crop);
  } else {
    crop_around_keypoints(w->depth_mm, window.tl(), w->keypoints_px, m.keypoint_crop, &w->robot_crop);
  }
  w->stage_s[2] += thread_cpu_s() - t;
}
void robot_frame(const Models& m, Worker* w, const Eigen::VectorXd& q, Mode mode) {
  robot_frame(m, m.robot, w, q, mode);
}

// Human frame: skinning, window from the mesh, render, noise, hand crop.
void human_frame(const Models& m, Worker* w, const HandPose& pose, uint64_t noise_seed, Mode mode) {
  const bool windowed = mode != Mode::kFull;
  double t = thread_cpu_s(), t1;
  pose_human_hand(m.hand, pose, &w->posed);
  const Camera camera = forearm_human_camera(pose.T_world_wrist);
  w->stage_s[3] += (t1 = thread_cpu_s()) - t;
  cv::Rect window(0, 0, camera.intrinsics.width_px, camera.intrinsics.height_px);
  // Margin 3: the noise model's edge band (2) and normal estimate look one pixel further.
  if (windowed) window = vertex_window(camera, w->posed.mesh.vertices, 3);
  w->human_renderer.render_mm(camera, {{&w->posed.mesh, Eigen::Isometry3f::Identity()}}, window, &w->depth_mm);
  w->stage_s[4] += (t = thread_cpu_s()) - t1;
  apply_sensor_noise(m.noise, camera.intrinsics, window.tl(), noise_seed, &w->depth_mm);
  w->stage_s[5] += (t1 = thread_cpu_s()) - t;
  crop_hand(w->depth_mm, window.tl(), m.hand_crop, &w->human_crop, &w->scratch);
  w->stage_s[6] += thread_cpu_s() - t1;
}

// A crop that keeps its own pixels (CropResult's image is a cv::Mat: a plain copy shares them,
// and the next crop into the worker's result would overwrite them).
CropResult deep_copy(const CropResult& crop) {
  CropResult copy = crop;
  copy.image = crop.image.clone();
  return copy;
}

bool same_crop(const CropResult& a, const CropResult& b) {
  return a.found == b.found && a.image.size() == b.image.size() &&
         std::memcmp(a.image.data, b.image.data, a.image.total() * sizeof(float)) == 0 &&
         a.window.centre_mm == b.window.centre_mm && a.geometry.box.x_px == b.geometry.box.x_px &&
         a.geometry.box.y_px == b.geometry.box.y_px && a.geometry.box.size_px == b.geometry.box.size_px;
}

// How two crops of the same scene differ: pixels foreground (< +1) in one only, and on pixels
// foreground in both the |difference| (crop units; 1 = 125 mm) and the depth-window centres.
struct CropDifference {
  std::vector<double> mask_px, mean_abs, max_abs, centre_mm;
  void add(const CropResult& a, const CropResult& b) {
    const cv::Mat1b fa = a.image < 1.0f, fb = b.image < 1.0f;
    mask_px.push_back(cv::countNonZero(fa != fb));
    const cv::Mat1b both = fa & fb;
    const cv::Mat1f d = cv::abs(a.image - b.image);
    double max = 0.0;
    cv::minMaxLoc(d, nullptr, &max, nullptr, nullptr, both);
    mean_abs.push_back(cv::mean(d, both)[0]);
    max_abs.push_back(max);
    centre_mm.push_back(std::abs(a.window.centre_mm - b.window.centre_mm));
  }
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

enum class Kind { kRobot, kHuman, kPair };

struct Rate {
  double per_s = 0.0;        // wall clock, all threads together
  double cpu_ms_each = 0.0;  // thread CPU time per frame (or pair)
  double stage_ms_each[7] = {0, 0, 0, 0, 0, 0, 0};  // thread CPU time per frame, by stage
};

// `threads` workers each doing `per_thread` frames of `kind`.
Rate run(const Models& m, std::vector<Worker>* workers, int threads, int per_thread, Kind kind,
         Mode mode, uint64_t seed) {
  std::vector<double> cpu_s(threads, 0.0);
  auto body = [&](int t) {
    Worker& w = (*workers)[t];
    std::fill(std::begin(w.stage_s), std::end(w.stage_s), 0.0);
    std::mt19937_64 rng(seed + 1000 * t);
    const double start = thread_cpu_s();
    for (int i = 0; i < per_thread; ++i) {
      if (kind != Kind::kHuman) robot_frame(m, &w, random_q(m.robot, &rng), mode);
      if (kind != Kind::kRobot) human_frame(m, &w, random_pose(&rng), rng(), mode);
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
  Rate rate{threads * per_thread / seconds, 1e3 * cpu_total / (threads * per_thread), {}};
  for (int t = 0; t < threads; ++t)
    for (int k = 0; k < 7; ++k) rate.stage_ms_each[k] += 1e3 * (*workers)[t].stage_s[k] / (threads * per_thread);
  return rate;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const int per_thread = argc > 2 ? std::max(1, std::atoi(argv[2])) : 200;
  const int segments = argc > 3 ? std::max(3, std::atoi(argv[3])) : kDefaultSegments;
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

    // Equivalence check: window renders crop exactly like full frames; the crop-resolution
    // robot render and the coarse tessellation against the full-frame crop of the fine mesh.
    {
      std::mt19937_64 rng(99);
      Worker& w = workers[0];
      int identical = 0, total = 0;
      double robot_window_px = 0, human_window_px = 0;
      CropDifference resolution, tessellation, both;
      const int frames = 100;
      for (int i = 0; i < frames; ++i) {
        const Eigen::VectorXd q = random_q(m.robot, &rng);
        const HandPose pose = random_pose(&rng);
        const uint64_t noise_seed = rng();
        robot_frame(m, &w, q, Mode::kFull);
        const CropResult robot_full = deep_copy(w.robot_crop);
        robot_frame(m, &w, q, Mode::kWindow);
        robot_window_px += static_cast<double>(w.depth_mm.total());
        identical += same_crop(robot_full, w.robot_crop);
        robot_frame(m, &w, q, Mode::kCrop);
        resolution.add(w.robot_crop, robot_full);
        const CropResult robot_crop_render = deep_copy(w.robot_crop);
        robot_frame(m, m.robot_fine, &w, q, Mode::kFull);
        tessellation.add(robot_full, w.robot_crop);
        both.add(robot_crop_render, w.robot_crop);
        human_frame(m, &w, pose, noise_seed, Mode::kFull);
        const CropResult human_full = deep_copy(w.human_crop);
        human_frame(m, &w, pose, noise_seed, Mode::kWindow);
        human_window_px += static_cast<double>(w.depth_mm.total());
        identical += same_crop(human_full, w.human_crop);
        total += 2;
      }
      std::printf("window vs full-frame crops: %d of %d identical (mean window: robot %.0f px, "
                  "human %.0f px, of %d)\n", identical, total, robot_window_px / frames,
                  human_window_px / frames, 640 * 480);
      if (identical != total) std::printf("WARNING: window crops differ from full-frame crops\n");
      std::printf("robot crops over %d frames, median (max) per frame: foreground px in one only | "
                  "mean |diff| | max |diff| on common foreground (crop units, 1 = 125 mm) | "
                  "window centre |diff| mm\n", frames);
      auto row = [](const char* what, const CropDifference& d) {
        auto mx = [](std::vector<double> v) { return *std::max_element(v.begin(), v.end()); };
        std::printf("  %-44s %5.0f (%4.0f) | %.4f (%.4f) | %.3f (%.3f) | %.2f (%.2f)\n", what,
                    median(d.mask_px), mx(d.mask_px), median(d.mean_abs), mx(d.mean_abs),
                    median(d.max_abs), mx(d.max_abs), median(d.centre_mm), mx(d.centre_mm));
      };
      char label[96];
      std::snprintf(label, sizeof label, "crop render vs full frame (segments %d)", segments);
      row(label, resolution);
      std::snprintf(label, sizeof label, "full frame, segments %d vs 24", segments);
      row(label, tessellation);
      std::snprintf(label, sizeof label, "crop render segments %d vs full frame 24", segments);
      row(label, both);
    }
    if (cull) {
      // Culling against no culling on the same frames: silhouette (foreground mask) and values.
      Worker plain(false);
      std::mt19937_64 rng(98);
      int mask_differences = 0, value_differences = 0;
      double max_diff_mm = 0.0;
      for (int i = 0; i < 50; ++i) {
        const Eigen::VectorXd q = random_q(m.robot, &rng);
        robot_frame(m, &plain, q, Mode::kFull);
        const cv::Mat1f a = plain.depth_mm.clone();
        robot_frame(m, &workers[0], q, Mode::kFull);
        const cv::Mat1f& b = workers[0].depth_mm;
        mask_differences += cv::countNonZero((a > 0) != (b > 0));
        value_differences += cv::countNonZero(a != b);
        double d = 0.0;
        cv::minMaxLoc(cv::abs(a - b), nullptr, &d, nullptr, nullptr, (a > 0) & (b > 0));
        max_diff_mm = std::max(max_diff_mm, d);
      }
      std::printf("robot culled vs plain renders (50 full frames): %d silhouette px differ, %d px differ "
                  "in value, max |diff| on common pixels %.4f mm\n", mask_differences,
                  value_differences, max_diff_mm);
    }

    std::printf("median of %d runs, %d frames per thread per run; wall-clock frames/s | thread CPU "
                "ms per frame:\n", runs, per_thread);
    std::printf("%-7s %-7s %20s %20s %20s\n", "mode", "threads", "robot", "human+noise", "pair");
    double pair_cpu_ms_crop = 0.0;
    std::vector<double> stage_ms[7];  // crop-mode pairs, every thread count and run
    for (Mode mode : {Mode::kFull, Mode::kWindow, Mode::kCrop}) {
      for (int threads : {1, 2}) {
        std::vector<double> robot, human, pairs, robot_cpu, human_cpu, pair_cpu;
        for (int r = 0; r < runs; ++r) {
          const int n = mode != Mode::kFull ? per_thread : std::max(1, per_thread / 4);
          const Rate a = run(m, &workers, threads, n, Kind::kRobot, mode, 17 + r);
          const Rate b = run(m, &workers, threads, n, Kind::kHuman, mode, 23 + r);
          const Rate c = run(m, &workers, threads, n, Kind::kPair, mode, 31 + r);
          robot.push_back(a.per_s);
          robot_cpu.push_back(a.cpu_ms_each);
          human.push_back(b.per_s);
          human_cpu.push_back(b.cpu_ms_each);
          pairs.push_back(c.per_s);
          pair_cpu.push_back(c.cpu_ms_each);
          if (mode == Mode::kCrop)
            for (int k = 0; k < 7; ++k) stage_ms[k].push_back(c.stage_ms_each[k]);
        }
        std::printf("%-7s %-7d %9.0f | %6.3f ms %9.0f | %6.3f ms %9.0f | %6.3f ms\n",
                    mode_name(mode), threads, median(robot), median(robot_cpu),
                    median(human), median(human_cpu), median(pairs), median(pair_cpu));
        if (mode == Mode::kCrop && threads == 2) pair_cpu_ms_crop = median(pair_cpu);
      }
    }
    std::printf("crop-mode pairs, thread CPU ms per pair by stage (median over runs and thread counts):\n");
    for (int k = 0; k < 7; ++k) std::printf("  %-13s %6.3f ms\n", kStageNames[k], median(stage_ms[k]));
    std::printf("crop-mode pairs on 2 otherwise idle cores (2 x 1000 / CPU ms per pair): ~%.0f pairs/s\n",
                2000.0 / pair_cpu_ms_crop);
    double load_end[3] = {0, 0, 0};
    if (getloadavg(load_end, 3) > 0) std::printf("load average at end: %.2f\n", load_end[0]);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
