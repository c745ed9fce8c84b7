// Small random Transteleop generators for the runtime tests: an nn/ TransteleopNet with random
// weights and BatchNorm statistics far from the identity (so folding them is exercised), its named
// tensors, and the folded inference model made from it.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/exec_context.h"
#include "nn/net/joint_output.h"
#include "nn/net/transteleop_net.h"
#include "runtime/model_export.h"
#include "render/shadow_builtin.h"

namespace transteleop {
namespace testing_models {

inline TransteleopConfig small_net(bool stn, int joints = 22) {
  TransteleopConfig c;
  c.use_stn = stn;
  c.image_size = 96;
  c.joints = joints;
  c.base_channels = 16;  // every encoder conv on the backend the real model takes (>= 16 channels)
  c.residual_blocks = 2;
  c.pose_width = 40;
  c.zr_width = 24;
  c.joint_hidden = {20, 12};
  c.decoder = true;  // the trained generator has one; export leaves it out
  return c;
}

struct RandomGenerator {
  std::unique_ptr<TransteleopNet> net;
  NamedTensors tensors;
  JointOutputMap joint_map;
  ModelInfo info;
};

// The release init, random BatchNorm scales and shifts, running statistics from training-mode
// forwards of crop-like inputs (so eval-mode activations are of the trained model's scale), and an
// STN that is not the identity.
inline RandomGenerator random_generator(const TransteleopConfig& config, uint64_t seed,
                                        JointOutput mode = JointOutput::kNormalized);

inline std::vector<float> random_input(int S, uint64_t seed);

inline RandomGenerator random_generator(const TransteleopConfig& config, uint64_t seed, JointOutput mode) {
  RandomGenerator g;
  g.net = std::make_unique<TransteleopNet>(config);
  Rng rng(seed);
  g.net->init(&rng);
  for (const ParamRef& p : g.net->params()) {
    const auto ends = [&](const std::string& tail) {
      return p.name.size() >= tail.size() && p.name.compare(p.name.size() - tail.size(), tail.size(), tail) == 0;
    };
    if (ends("bn.weight"))
      for (int64_t i = 0; i < p.value->size(); ++i) (*p.value)[i] = float(rng.uniform(0.5, 1.5));
    else if (ends("bn.bias") || p.name.rfind("stn.fc3.", 0) == 0)
      for (int64_t i = 0; i < p.value->size(); ++i) (*p.value)[i] += float(rng.normal(0.0, 0.1));
  }
  // The joint module's last layer (no BatchNorm after it) at unit gain, so the outputs vary by
  // about a radian with the input.
  const std::string last = str("joint.fc", config.joint_hidden.size(), ".fc.weight");
  for (const ParamRef& p : g.net->params())
    if (p.name == last)
      for (int64_t i = 0; i < p.value->size(); ++i)
        (*p.value)[i] = float(rng.normal(0.0, 1.0 / std::sqrt(double(p.value->dim(1)))));
  // Running statistics from zero, unbiased afterwards (momentum 0.1: weight 1 - 0.9^steps), so they
  // are the activations' own and not the initial (0, 1).
  for (const ParamRef& b : g.net->buffers()) b.value->zero();
  const int steps = 12;
  {
    ThreadPool pool(2);
    ExecContext ctx(&pool);
    ctx.training = true;
    const int S = config.image_size, N = 4;
    Tensor batch({N, 1, S, S});
    for (int step = 0; step < steps; ++step) {
      for (int n = 0; n < N; ++n) {
        const std::vector<float> x = random_input(S, seed * 1000 + step * N + n);
        std::copy(x.begin(), x.end(), batch.data() + int64_t(n) * S * S);
      }
      g.net->forward(ctx, batch, &rng);
    }
  }
  const float unbias = float(1.0 / (1.0 - std::pow(0.9, steps)));
  for (const ParamRef& b : g.net->buffers())
    for (int64_t i = 0; i < b.value->size(); ++i) (*b.value)[i] *= unbias;
  for (const ParamRef& p : g.net->params()) g.tensors[p.name] = p.value;
  for (const ParamRef& b : g.net->buffers()) g.tensors[b.name] = b.value;
  std::vector<double> lo, hi;
  std::vector<std::string> names;
  if (config.joints == 22) {
    const ReleaseJointLimits lim = shadow_release_joint_limits();
    lo.assign(lim.lower_rad.data(), lim.lower_rad.data() + lim.lower_rad.size());
    hi.assign(lim.upper_rad.data(), lim.upper_rad.data() + lim.upper_rad.size());
    names = shadow_release_joint_names();
  } else {
    for (int j = 0; j < config.joints; ++j) {
      lo.push_back(-0.2 * (j + 1));
      hi.push_back(0.3 * (j + 1));
      names.push_back(str("j", j));
    }
  }
  g.joint_map = JointOutputMap::with_limits(mode, lo, hi);
  g.info.model_kind = "transteleop";
  g.info.joint_names = names;
  g.info.lower_rad = lo;
  g.info.upper_rad = hi;
  g.info.config_digest = "0badc0de";
  g.info.source = "test";
  return g;
}

// A random (S, S) input like a crop: a blob of values in [-1, 1) on a +1 background.
inline std::vector<float> random_input(int S, uint64_t seed) {
  Rng rng(seed);
  std::vector<float> x(size_t(S) * S, 1.f);
  const double cx = rng.uniform(0.35, 0.65) * S, cy = rng.uniform(0.35, 0.65) * S;
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S; ++j) {
      const double d = std::hypot(i - cy, j - cx) / S;
      if (d < 0.3) x[size_t(i) * S + j] = float(-0.8 + 2.0 * d + rng.uniform(-0.05, 0.05));
    }
  return x;
}

}  // namespace testing_models
}  // namespace transteleop
