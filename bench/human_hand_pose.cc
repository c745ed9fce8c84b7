// Posing speed of the human hand model (one thread): full pose (forward kinematics + linear blend
// skinning of 1360 vertices + keypoints) and keypoints only, over seeded random poses.
//   bench_human_hand_pose [path/to/right.glb]
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "core/error.h"
#include "render/human_hand_skinning.h"

using namespace transteleop;

namespace {

std::vector<HandPose> random_poses(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<HandPose> poses(n);
  for (HandPose& p : poses) {
    for (int i = 0; i < kNumHandDofs; ++i) {
      const AngleRange r = hand_dof_limits(static_cast<HandDof>(i));
      p.angles_rad[i] = std::uniform_real_distribution<double>(r.lower_rad, r.upper_rad)(rng);
    }
    p.scale = std::uniform_real_distribution<double>(kMinHandScale, kMaxHandScale)(rng);
    p.T_world_wrist.linear() =
        Eigen::AngleAxisd(std::uniform_real_distribution<double>(-3.0, 3.0)(rng),
                          Eigen::Vector3d::Random().normalized())
            .toRotationMatrix();
    p.T_world_wrist.translation() = Eigen::Vector3d(0.0, 0.0, 0.4);
  }
  return poses;
}

template <typename F>
double seconds_per_call(int calls, F&& f) {
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < calls; ++i) f(i);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / calls;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : default_human_hand_path(HandSide::kRight);
  try {
    const HumanHandModel model = HumanHandModel::load(path, HandSide::kRight);
    const std::vector<HandPose> poses = random_poses(1000, 1);
    constexpr int kCalls = 20000;

    PosedHand posed;
    pose_human_hand(model, poses[0], &posed);  // first call sizes the buffers
    double checksum = 0.0;
    const double full_s = seconds_per_call(kCalls, [&](int i) {
      pose_human_hand(model, poses[i % poses.size()], &posed);
      checksum += posed.mesh.vertices[i % posed.mesh.vertices.size()].x();
    });
    std::array<Eigen::Vector3d, kNumBigHandKeypoints> keypoints;
    const double keypoints_s = seconds_per_call(kCalls, [&](int i) {
      pose_human_hand_keypoints(model, poses[i % poses.size()], &keypoints);
      checksum += keypoints[i % kNumBigHandKeypoints].x();
    });
    std::printf("human hand posing (%s, %d vertices, %zu triangles), one thread\n", path.c_str(),
                model.num_vertices(), model.bind_mesh().triangles.size());
    std::printf("  full pose (FK + LBS + keypoints): %8.2f us  = %8.0f poses/s\n", full_s * 1e6,
                1.0 / full_s);
    std::printf("  keypoints only (FK):              %8.2f us  = %8.0f poses/s\n",
                keypoints_s * 1e6, 1.0 / keypoints_s);
    std::printf("  (checksum %.3f)\n", checksum);
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_human_hand_pose: %s\n", e.what());
    return 1;
  }
  return 0;
}
