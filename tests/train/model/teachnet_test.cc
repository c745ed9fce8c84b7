// TeachNet: a finite-difference check of a whole small branch in double (input of every stage,
// every parameter, both outputs), the release shapes, and the model: the loss falls, the
// consistency term's gradient stops at the robot embedding, the reducer contract.
#include "train/model/teachnet_model.h"

#include <gtest/gtest.h>

#include "tests/nn/grad_check.h"
#include "tests/train/model/model_test_support.h"
#include "train/model/release_joint_map.h"

namespace transteleop {
namespace {

using testing::GradVar;
using testing::TensorD;

TeachNetConfig tiny_net() {
  TeachNetConfig c;
  c.image_size = 24;  // stem 12, pool 5, stages 3, 2
  c.joints = 3;
  c.stem_channels = 3;
  c.stage_channels = {4, 5};
  c.fc_widths = {6, 4};
  return c;
}

TEST(TeachNetTest, BranchGradientsMatchFiniteDifferences) {
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  TeachNetBranchT<double> net(tiny_net());
  EXPECT_EQ(net.flat_features(), 5 * 2 * 2);
  Rng rng(1);
  for (auto& p : net.params()) *p.value = testing::random_tensor(p.value->shape(), &rng, -0.8, 0.8);
  TensorD x = testing::random_tensor({4, 1, 24, 24}, &rng);
  auto out = net.forward(ctx, x);
  ASSERT_EQ(out.embedding->shape(), (Shape{4, 4}));
  ASSERT_EQ(out.joints->shape(), (Shape{4, 3}));
  const TensorD r_emb = testing::random_tensor(out.embedding->shape(), &rng);
  const TensorD r_joints = testing::random_tensor(out.joints->shape(), &rng);
  // Both outputs carry a gradient: L = <e, r_e> + <q, r_q>.
  auto loss = [&] {
    auto o = net.forward(ctx, x);
    return testing::dot(*o.embedding, r_emb) + testing::dot(*o.joints, r_joints);
  };
  for (auto& p : net.params()) p.grad->zero();
  loss();
  net.backward(ctx, r_emb, r_joints);
  std::vector<GradVar> vars;
  for (auto& p : net.params()) vars.push_back({p.name, p.value, p.grad});
  const auto res = testing::check_gradients(vars, loss, &rng, 60);
  EXPECT_GRADIENTS_OK(res);
  EXPECT_GT(res.checked, 500);
  // Deliberately wrong: a stage conv's gradient off in one coordinate fails the check.
  for (auto& v : vars)
    if (v.name == "stage0.x2a.conv.weight") {
      const_cast<TensorD*>(v.grad)->operator[](0) += 0.01;
      EXPECT_FALSE(testing::check_gradients({v}, loss, &rng, 200).passed);
    }
}

TEST(TeachNetTest, ReleaseShapes) {
  TeachNetBranch branch{TeachNetConfig{}};
  EXPECT_EQ(branch.flat_features(), 512 * 3 * 3);  // 96 -> 48 -> 23 -> 12 -> 6 -> 3
  int64_t n = 0;
  for (auto& p : branch.params()) n += p.value->size();
  std::printf("TeachNet branch: %lld parameters\n", (long long)n);
  EXPECT_GT(n, 9'000'000);
  EXPECT_LT(n, 11'000'000);
}

ModelConfig tiny_model() {
  ModelConfig c = default_model_config(ModelKind::kTeachNet);
  c.teachnet.stem_channels = 4;
  c.teachnet.stage_channels = {8, 8, 8};
  c.teachnet.fc_widths = {32, 16};
  return c;
}

TEST(TeachNetTest, LossFallsAndReducerContract) {
  {
    TeachNetModel model(tiny_model());
    Rng rng(2);
    const Batch batch = testing::init_and_draw_batch(&model, 4, &rng);
    const auto totals = testing::expect_loss_falls(&model, batch, 30, 0.5);
    std::printf("total %.4f -> %.4f\n", totals.front(), totals.back());
  }
  TeachNetModel model(tiny_model());
  Rng rng(3);
  const Batch batch = testing::init_and_draw_batch(&model, 2, &rng);
  testing::expect_reducer_contract(&model, batch);
  testing::expect_deterministic_eval_predict(&model, batch);
}

// With only the consistency term (and the human terms), the robot branch gets no gradient:
// MSE(e_h, stop_grad(e_r)).
TEST(TeachNetTest, ConsistencyGradientStopsAtTheRobotEmbedding) {
  ModelConfig c = tiny_model();
  c.loss.robot_weight = 0;
  c.loss.joint_limit_weight = 0;
  c.loss.human_weight = 0;
  TeachNetModel model(c);
  Rng rng(4);
  const Batch batch = testing::init_and_draw_batch(&model, 3, &rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  double human = 0, robot = 0;
  const auto t = model.train_step(ctx, batch, &rng, [&](const std::vector<ParamRef>& g) {
    for (auto& p : g)
      for (int64_t i = 0; i < p.grad->size(); ++i)
        (p.name.rfind("human.", 0) == 0 ? human : robot) += std::abs((*p.grad)[i]);
  });
  EXPECT_GT(testing::term(t, "consistency"), 0);
  EXPECT_NEAR(testing::term(t, "total"), testing::term(t, "consistency"), 1e-6);
  EXPECT_GT(human, 0);
  EXPECT_EQ(robot, 0);
}

// The hinge: joints outside the release limits are pushed back in. With only the limit term
// and outputs far outside, the hinge value is the summed excess.
TEST(TeachNetTest, JointLimitTermCountsBothBranches) {
  ModelConfig c = tiny_model();
  TeachNetModel model(c);
  Rng rng(5);
  model.init(&rng);
  for (auto& p : model.params())
    if (p.name.ends_with("head.bias")) p.value->fill(5.f);  // every angle 5 rad: above all limits
    else if (p.name.ends_with("head.weight")) p.value->zero();
  const Batch batch = testing::random_batch(2, &rng);
  const JointOutputMap m = release_joint_map(JointOutput::kRadians);
  double excess = 0;
  for (int j = 0; j < 22; ++j) excess += 5.0 - m.upper_rad[j];
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  const auto t = model.train_step(ctx, batch, &rng, [](const std::vector<ParamRef>&) {});
  EXPECT_NEAR(testing::term(t, "joint_limit"), 2 * excess, 1e-4);
}

// The hinge's gradient through the joint output mapping: with only the limit term and every
// angle above its upper limit, dL/d(head bias_j) = sum_n (1/N) dtheta/dout = 1 (radians) or
// upper_j - lower_j (normalized).
TEST(TeachNetTest, JointLimitGradientThroughTheOutputMapping) {
  for (JointOutput mode : {JointOutput::kRadians, JointOutput::kNormalized}) {
    ModelConfig c = tiny_model();
    c.joint_output = mode;
    c.loss.robot_weight = c.loss.human_weight = c.loss.consistency_weight = 0;
    TeachNetModel model(c);
    Rng rng(6);
    model.init(&rng);
    for (auto& p : model.params())
      if (p.name.ends_with("head.bias")) p.value->fill(5.f);
      else if (p.name.ends_with("head.weight")) p.value->zero();
    const Batch batch = testing::random_batch(3, &rng);
    const JointOutputMap m = release_joint_map(mode);
    ThreadPool pool(2);
    ExecContext ctx(&pool);
    int checked = 0;
    model.train_step(ctx, batch, &rng, [&](const std::vector<ParamRef>& g) {
      for (auto& p : g) {
        if (!p.name.ends_with("head.bias")) continue;
        for (int j = 0; j < 22; ++j, ++checked) {
          const float expected = mode == JointOutput::kRadians ? 1.f : m.upper_rad[j] - m.lower_rad[j];
          EXPECT_NEAR((*p.grad)[j], expected, 1e-5) << p.name << " joint " << j;
        }
      }
    });
    EXPECT_EQ(checked, 44);
  }
}

}  // namespace
}  // namespace transteleop
