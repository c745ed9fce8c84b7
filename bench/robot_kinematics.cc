// Speed of the robot model's kinematics (one thread), what the IK calls in its inner loop:
// forward kinematics of all links, and one keypoint's point Jacobian, over seeded random joints.
//   bench_robot_kinematics [MODEL]   (default builtin:shadow_e_right)
#include <cmath>
#include <cstdio>
#include <ctime>
#include <random>
#include <vector>

#include "core/error.h"
#include "render/kinematics.h"
#include "render/robot_loader.h"

using namespace transteleop;

namespace {

// Thread CPU time, not wall time: the development machine is shared, and time spent waiting for
// a core would swamp sub-microsecond calls.
double thread_cpu_s() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

template <typename F>
double seconds_per_call(int calls, F&& f) {
  const double start = thread_cpu_s();
  for (int i = 0; i < calls; ++i) f(i);
  return (thread_cpu_s() - start) / calls;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string spec = argc > 1 ? argv[1] : "builtin:shadow_e_right";
    RobotLoadOptions options;
    options.load_meshes = false;
    const RobotModel model = load_robot_model(spec, options);

    std::mt19937 rng(1);
    std::vector<Eigen::VectorXd> qs(1000);
    for (Eigen::VectorXd& q : qs) {
      q.resize(model.num_dofs());
      for (int i = 0; i < model.num_dofs(); ++i) {
        const double lo = std::isfinite(model.lower_limits()[i]) ? model.lower_limits()[i] : -3.0;
        const double hi = std::isfinite(model.upper_limits()[i]) ? model.upper_limits()[i] : 3.0;
        q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
      }
    }
    const int tip = model.num_links() - 1;  // the last link in tree order: a leaf
    LinkPoses T;
    Eigen::Matrix3Xd J;
    forward_kinematics(model, qs[0], &T);
    double checksum = 0.0;  // keeps the optimiser from dropping the work
    const int calls = 200000;
    const double fk_s = seconds_per_call(calls, [&](int i) {
      forward_kinematics(model, qs[i % qs.size()], &T);
      checksum += T[tip].translation().x();
    });
    const double jac_s = seconds_per_call(calls, [&](int i) {
      point_jacobian(model, T, tip, Eigen::Vector3d(0, 0, 0.01), &J);
      checksum += J(0, i % model.num_dofs());
    });
    std::printf("model %s: %d links, %d dofs; leaf link %s\n", spec.c_str(), model.num_links(),
                model.num_dofs(), model.link(tip).name.c_str());
    std::printf("forward_kinematics (all links): %.3f us/call (thread CPU time)\n", fk_s * 1e6);
    std::printf("point_jacobian (one leaf point): %.3f us/call (thread CPU time)\n", jac_s * 1e6);
    std::printf("(checksum %.3f)\n", checksum);
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "bench_robot_kinematics: %s\n", e.what());
    return 1;
  }
}
