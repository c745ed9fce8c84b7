// Rendering + cropping speed of dataset pairs: robot-hand frames (built-in Shadow hand, seeded
// random joints, frontal camera, keypoint crop) and human-hand frames (WebXR hand, seeded random
// poses, forearm SR300 camera, sensor noise, hand crop), one DepthRenderer per thread, at 1 and 2
// threads, full-frame renders against window renders (only the region the crop can read).
//   bench_render [runs=5] [pairs_per_thread=200]
// Prints the median over the runs. llvmpipe's own rasterizer threads: set LP_NUM_THREADS in the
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

struct Models {
  RobotModel robot = load_robot_model("builtin:shadow_e_right");
  HumanHandModel hand = HumanHandModel::load(default_human_hand_path(HandSide::kRight), HandSide::kRight);
  std::vector<int> keypoint_links;
  Camera robot_camera = frontal_robot_camera();
  SensorNoiseOptions noise;
  HandCropOptions hand_crop;
  KeypointCropOptions keypoint_crop;
  Models() {
    for (const std::string& name : shadow_keypoint_link_names())
      keypoint_links.push_back(robot.link_index(name));
  }
};

// One worker's reusable state: its renderer and buffers.
struct Worker {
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

// Frames per second of `threads` workers each doing `per_thread` frames of `kind`.
double run(const Models& m, std::vector<Worker>* workers, int threads, int per_thread, Kind kind,
           bool windowed, uint64_t seed) {
  auto body = [&](int t) {
    Worker& w = (*workers)[t];
    std::mt19937_64 rng(seed + 1000 * t);
    for (int i = 0; i < per_thread; ++i) {
      if (kind != Kind::kHuman) robot_frame(m, &w, random_q(m.robot, &rng), windowed);
      if (kind != Kind::kRobot) human_frame(m, &w, random_pose(&rng), rng(), windowed);
    }
  };
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(body, t);
  for (std::thread& th : pool) th.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return threads * per_thread / seconds;
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const int per_thread = argc > 2 ? std::max(1, std::atoi(argv[2])) : 200;
  try {
    const Models m;
    std::vector<Worker> workers(2);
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
    std::printf("robot: %zu triangles (built-in Shadow hand), human: %zu triangles (WebXR hand)\n",
                robot_triangles, m.hand.bind_mesh().triangles.size());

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

    std::printf("median of %d runs, %d frames per thread per run (frames/s):\n", runs, per_thread);
    std::printf("%-8s %-7s %12s %12s %12s\n", "render", "threads", "robot", "human+noise", "pairs");
    for (bool windowed : {false, true}) {
      for (int threads : {1, 2}) {
        std::vector<double> robot, human, pairs;
        for (int r = 0; r < runs; ++r) {
          const int n = windowed ? per_thread : std::max(1, per_thread / 4);
          robot.push_back(run(m, &workers, threads, n, Kind::kRobot, windowed, 17 + r));
          human.push_back(run(m, &workers, threads, n, Kind::kHuman, windowed, 23 + r));
          pairs.push_back(run(m, &workers, threads, n, Kind::kPair, windowed, 31 + r));
        }
        std::printf("%-8s %-7d %12.0f %12.0f %12.0f\n", windowed ? "window" : "full", threads,
                    median(robot), median(human), median(pairs));
      }
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_render: %s\n", e.what());
    return 1;
  }
  return 0;
}
