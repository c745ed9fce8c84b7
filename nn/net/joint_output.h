// How a network's joint output becomes joint angles (docs/paper_facts.md §1 and §3).
//   normalized (the release): theta_j = out_j * (upper_j - lower_j) + lower_j, with the release
//     limits of docs/paper_facts.md §3, so out = 0..1 spans each joint's range. The joint MSE is then
//     taken on the normalised values (out against (theta_target - lower) / (upper - lower)), as
//     the release does; the range of each joint weights its error.
//   radians: theta = out, the MSE is on radians.
// out, theta: (N, J) with J = 22 in docs/paper_facts.md §3 order.
#pragma once

#include <vector>

#include "nn/tensor.h"

namespace transteleop {

enum class JointOutput { kNormalized, kRadians };

struct JointOutputMap {
  JointOutput mode = JointOutput::kNormalized;
  Tensor lower_rad, upper_rad;  // (J) release limits

  // The map for joint limits lower_rad[j] <= theta_j <= upper_rad[j] (the training data's
  // release limits: train/model/release_joint_map.h; an exported model stores its own).
  static JointOutputMap with_limits(JointOutput mode, const std::vector<double>& lower_rad,
                                    const std::vector<double>& upper_rad) {
    TT_CHECK(lower_rad.size() == upper_rad.size(), "joint limits: ", lower_rad.size(),
             " lower against ", upper_rad.size(), " upper");
    JointOutputMap m;
    m.mode = mode;
    const int J = int(lower_rad.size());
    m.lower_rad.resize({J});
    m.upper_rad.resize({J});
    for (int j = 0; j < J; ++j) {
      m.lower_rad[j] = float(lower_rad[j]);
      m.upper_rad[j] = float(upper_rad[j]);
    }
    return m;
  }
  int joints() const { return int(lower_rad.size()); }

  // theta = out * (upper - lower) + lower (normalized) or out (radians).
  void to_radians(const Tensor& out, Tensor* theta) const {
    map_joints(out, theta,
               [&](float v, int j) { return v * (upper_rad[j] - lower_rad[j]) + lower_rad[j]; });
  }
  // The inverse, for the targets: out = (theta - lower) / (upper - lower).
  void to_output(const Tensor& theta, Tensor* out) const {
    map_joints(theta, out,
               [&](float v, int j) { return (v - lower_rad[j]) / (upper_rad[j] - lower_rad[j]); });
  }
  // dL/dout = dL/dtheta * (upper - lower) (normalized), or dL/dtheta (radians); in place.
  void theta_grad_to_output(Tensor* g) const {
    check(*g);
    if (mode == JointOutput::kRadians) return;
    const int J = g->dim(1);
    for (int64_t i = 0; i < g->size(); ++i) (*g)[i] *= upper_rad[i % J] - lower_rad[i % J];
  }

 private:
  // dst[n][j] = f(src[n][j], j) (normalized) or src[n][j] (radians); src, dst: (N, joints).
  template <typename F>
  void map_joints(const Tensor& src, Tensor* dst, F f) const {
    check(src);
    dst->resize(src.shape());
    const int J = src.dim(1);
    for (int64_t i = 0; i < src.size(); ++i)
      (*dst)[i] = mode == JointOutput::kRadians ? src[i] : f(src[i], int(i % J));
  }
  void check(const Tensor& t) const {
    TT_CHECK(t.rank() == 2 && t.dim(1) == joints(), "joint tensor ", t.shape(), " expected (N, ",
             joints(), ")");
  }
};

}  // namespace transteleop
