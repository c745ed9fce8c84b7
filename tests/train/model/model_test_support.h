// Shared helpers of the model tests: a small random batch, tiny model configs, a reducer that
// counts its calls and checks it runs before its optimizer's step, and the training checks every
// model must pass.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "train/data/batch.h"
#include "train/model/model.h"
#include "train/model/model_config.h"
#include "train/model/release_joint_map.h"

namespace transteleop::testing {

// N random pairs: human and robot images in [-1, 1] (a blob on +1 background), alpha in [0, 1],
// joints inside the release limits.
inline Batch random_batch(int N, Rng* rng) {
  Batch b;
  b.human.resize({N, 1, 96, 96});
  b.robot.resize({N, 1, 96, 96});
  b.alpha.resize({N, 1, 96, 96});
  b.joints.resize({N, 22});
  const JointOutputMap limits = release_joint_map(JointOutput::kNormalized);
  for (int n = 0; n < N; ++n) {
    const double cx = rng->uniform(30, 66), cy = rng->uniform(30, 66), r = rng->uniform(15, 30);
    for (int y = 0; y < 96; ++y)
      for (int x = 0; x < 96; ++x) {
        const int64_t i = (int64_t(n) * 96 + y) * 96 + x;
        const double d = std::hypot(x - cx, y - cy) / r;
        b.human[i] = d < 1 ? float(d - 0.5 + 0.05 * rng->uniform(-1, 1)) : 1.f;
        b.robot[i] = d < 1.1 ? float(0.8 * d - 0.6) : 1.f;
        b.alpha[i] = float(rng->uniform(0, 1));
      }
    for (int j = 0; j < 22; ++j)
      b.joints[n * 22 + j] = float(limits.lower_rad[j] + rng->uniform(0.1, 0.9) *
                                                           (limits.upper_rad[j] - limits.lower_rad[j]));
    b.sample_index.push_back(n);
  }
  b.global_offset = 0;
  b.global_size = N;
  return b;
}

// Draws the model's weights, then a batch of N pairs, from rng (in that order).
inline Batch init_and_draw_batch(Model* model, int N, Rng* rng) {
  model->init(rng);
  return random_batch(N, rng);
}

// The compact Transteleop structure shrunk for tests (base width 4: 64 channels at 6x6).
inline void make_tiny(TransteleopConfig* net) {
  net->base_channels = 4;
  net->residual_blocks = 1;
  net->pose_width = 32;
  net->zr_width = 32;
  net->joint_hidden = {32, 16};
}

inline double term(const std::vector<LossTerm>& terms, const std::string& name) {
  for (auto& t : terms)
    if (t.name == name) return t.value;
  ADD_FAILURE() << "no loss term '" << name << "'";
  return NAN;
}

// Counts calls; for each, checks that the group is exactly one optimizer's parameter list (in
// order) whose step has not run yet, and that the gradients are finite and not all zero.
struct CountingReducer {
  Model* model = nullptr;
  int calls = 0;
  std::vector<int> optimizer_of_call;
  std::vector<int64_t> steps_at_call;
  GradReducer fn() {
    return [this](const std::vector<ParamRef>& group) {
      ++calls;
      int which = -1;
      auto opts = model->optimizers();
      for (size_t o = 0; o < opts.size(); ++o) {
        const auto& p = opts[o]->params();
        bool same = p.size() == group.size();
        for (size_t i = 0; same && i < p.size(); ++i) same = p[i].value == group[i].value;
        if (same) which = int(o);
      }
      optimizer_of_call.push_back(which);
      steps_at_call.push_back(which >= 0 ? opts[which]->steps() : -1);
      double norm = 0;
      for (auto& p : group)
        for (int64_t i = 0; i < p.grad->size(); ++i) norm += double((*p.grad)[i]) * (*p.grad)[i];
      EXPECT_TRUE(std::isfinite(norm) && norm > 0) << "gradient norm^2 " << norm;
    };
  }
};

// One step with a counting reducer: reduce is called once per optimizer, each before its step.
inline void expect_reduce_once_per_optimizer_before_step(Model* model, const Batch& batch) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(5);
  CountingReducer r;
  r.model = model;
  const auto opts = model->optimizers();
  std::vector<int64_t> before;
  for (auto* o : opts) before.push_back(o->steps());
  model->train_step(ctx, batch, &rng, r.fn());
  ASSERT_EQ(r.calls, int(opts.size()));
  std::set<int> seen(r.optimizer_of_call.begin(), r.optimizer_of_call.end());
  EXPECT_EQ(seen.size(), opts.size()) << "each optimizer's parameters reduced exactly once";
  for (int c = 0; c < r.calls; ++c) {
    ASSERT_GE(r.optimizer_of_call[c], 0) << "call " << c << " is not an optimizer's parameter list";
    EXPECT_EQ(r.steps_at_call[c], before[r.optimizer_of_call[c]]) << "reduce after the step";
  }
  for (size_t o = 0; o < opts.size(); ++o) EXPECT_EQ(opts[o]->steps(), before[o] + 1);
}

// A reducer that zeroes the gradients: nothing may move (the step uses the reduced gradients;
// Adam or SGD from fresh state with g = 0 leaves p unchanged). Call it on a fresh model.
inline void expect_step_uses_reduced_gradients(Model* model, const Batch& batch) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(6);
  std::vector<std::vector<float>> before;
  for (auto& p : model->params()) before.emplace_back(p.value->data(), p.value->data() + p.value->size());
  model->train_step(ctx, batch, &rng, [](const std::vector<ParamRef>& g) { zero_grads(g); });
  auto params = model->params();
  for (size_t k = 0; k < params.size(); ++k)
    for (int64_t i = 0; i < params[k].value->size(); ++i)
      ASSERT_EQ((*params[k].value)[i], before[k][i]) << params[k].name << " moved";
}

inline void expect_unique_names(Model* model) {
  std::set<std::string> names;
  for (auto& p : model->params()) EXPECT_TRUE(names.insert(p.name).second) << "duplicate " << p.name;
  for (auto& p : model->buffers()) EXPECT_TRUE(names.insert(p.name).second) << "duplicate " << p.name;
  EXPECT_GT(model->params().size(), 0u);
}

// The reducer contract every model keeps, checked on a fresh model: the step uses the reduced
// gradients, each optimizer's parameters are reduced once before its step, the names are unique.
inline void expect_reducer_contract(Model* model, const Batch& batch) {
  expect_step_uses_reduced_gradients(model, batch);  // needs the fresh optimizer
  expect_reduce_once_per_optimizer_before_step(model, batch);
  expect_unique_names(model);
}

// Steps on one fixed batch: the total loss must fall (mean of the last 3 below 60% of the first).
inline std::vector<double> expect_loss_falls(Model* model, const Batch& batch, int steps,
                                             double factor = 0.6) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Rng rng(7);
  std::vector<double> totals;
  for (int s = 0; s < steps; ++s) {
    const auto t = model->train_step(ctx, batch, &rng, [](const std::vector<ParamRef>&) {});
    EXPECT_EQ(t.at(0).name, "total");
    totals.push_back(t.at(0).value);
  }
  const double last = (totals[steps - 1] + totals[steps - 2] + totals[steps - 3]) / 3;
  EXPECT_LT(last, factor * totals[0]) << "loss " << totals[0] << " -> " << last;
  return totals;
}

// predict_joints in eval mode: (N, 22), finite, the same for two calls.
inline void expect_deterministic_eval_predict(Model* model, const Batch& batch) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.training = false;
  Tensor first;
  first.copy_from(model->predict_joints(ctx, batch));
  ASSERT_EQ(first.shape(), (Shape{int(batch.size()), 22}));
  const Tensor& second = model->predict_joints(ctx, batch);
  for (int64_t i = 0; i < first.size(); ++i) {
    ASSERT_TRUE(std::isfinite(first[i]));
    ASSERT_EQ(first[i], second[i]) << "at " << i;
  }
}

}  // namespace transteleop::testing
