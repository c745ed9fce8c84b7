// TransteleopModel (and Transteleop without STN): training steps on a tiny random batch, the
// reducer contract, the joint output mapping, eval determinism; the factory builds every kind.
#include "train/model/transteleop_model.h"

#include <gtest/gtest.h>

#include "core/config_reader.h"
#include "tests/train/model/model_test_support.h"
#include "train/losses/mse_loss.h"
#include "train/model/release_joint_map.h"

namespace transteleop {
namespace {

ModelConfig tiny_config(bool stn) {
  ModelConfig c = default_model_config(ModelKind::kTransteleop);
  c.net.use_stn = stn;
  testing::make_tiny(&c.net);
  return c;
}

TEST(TransteleopModelTest, LossFallsOnAFixedBatch) {
  for (bool stn : {true, false}) {
    TransteleopModel model(tiny_config(stn));
    Rng rng(1);
    const Batch batch = testing::init_and_draw_batch(&model, 4, &rng);
    const auto totals = testing::expect_loss_falls(&model, batch, 12);
    EXPECT_EQ(model.optimizers()[0]->steps(), 12);
    std::printf("stn %d: total %.4f -> %.4f\n", int(stn), totals.front(), totals.back());
  }
}

TEST(TransteleopModelTest, TermsAreTheWeightedHandLoss) {
  ModelConfig c = tiny_config(true);
  c.loss.joint_weight = 3;
  TransteleopModel model(c);
  Rng rng(2);
  const Batch batch = testing::init_and_draw_batch(&model, 3, &rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  const auto t = model.train_step(ctx, batch, &rng, [](const std::vector<ParamRef>&) {});
  ASSERT_EQ(t[0].name, "total");
  EXPECT_NEAR(t[0].value, testing::term(t, "recon") + 3 * testing::term(t, "joint"), 1e-5);
  EXPECT_GT(testing::term(t, "joint_rad"), 0);
}

TEST(TransteleopModelTest, ReducerIsCalledOnceBeforeTheStep) {
  TransteleopModel model(tiny_config(true));
  Rng rng(3);
  const Batch batch = testing::init_and_draw_batch(&model, 2, &rng);
  testing::expect_reducer_contract(&model, batch);
  // Every parameter is trained by the one optimizer.
  EXPECT_EQ(model.optimizers()[0]->params().size(), model.params().size());
}

TEST(TransteleopModelTest, PredictsRadiansThroughTheReleaseMapping) {
  for (JointOutput mode : {JointOutput::kNormalized, JointOutput::kRadians}) {
    ModelConfig c = tiny_config(false);
    c.joint_output = mode;
    TransteleopModel model(c);
    Rng rng(4);
    const Batch batch = testing::init_and_draw_batch(&model, 3, &rng);
    testing::expect_deterministic_eval_predict(&model, batch);
    ThreadPool pool(2);
    ExecContext ctx(&pool);
    ctx.training = false;
    Tensor theta;
    theta.copy_from(model.predict_joints(ctx, batch));
    Rng unused(0);
    const Tensor& out = *model.net().forward(ctx, batch.human, &unused).joints;
    const JointOutputMap m = release_joint_map(JointOutput::kNormalized);
    for (int n = 0; n < 3; ++n)
      for (int j = 0; j < 22; ++j) {
        const float o = out[n * 22 + j];
        const float expected = mode == JointOutput::kRadians
                                   ? o
                                   : o * (m.upper_rad[j] - m.lower_rad[j]) + m.lower_rad[j];
        EXPECT_NEAR(theta[n * 22 + j], expected, 1e-6) << "joint " << j;
      }
  }
  // The release limits: THJ5 (index 17) spans [-1.047, 1.047], LFJ5 (index 4) [0, 0.785].
  const JointOutputMap m = release_joint_map(JointOutput::kNormalized);
  EXPECT_FLOAT_EQ(m.lower_rad[17], -1.047f);
  EXPECT_FLOAT_EQ(m.upper_rad[4], 0.785f);
  Tensor t({1, 22}), back, out;
  for (int j = 0; j < 22; ++j) t[j] = 0.5f * (m.lower_rad[j] + m.upper_rad[j]);
  m.to_output(t, &out);
  for (int j = 0; j < 22; ++j) EXPECT_NEAR(out[j], 0.5f, 1e-6);
  m.to_radians(out, &back);
  for (int j = 0; j < 22; ++j) EXPECT_NEAR(back[j], t[j], 1e-6);
}

TEST(TransteleopModelTest, NormalizedJointLossIsOnNormalisedValues) {
  // With every output at 0 (weights of the last FC zero), the normalised MSE is the mean of
  // ((theta - lower) / (upper - lower))^2 and the rad MSE the mean of (theta - lower)^2.
  ModelConfig c = tiny_config(false);
  TransteleopModel model(c);
  Rng rng(8);
  model.init(&rng);
  for (auto& p : model.params())
    if (p.name.rfind("joint.fc2.", 0) == 0) p.value->zero();
  const Batch batch = testing::random_batch(2, &rng);
  const JointOutputMap m = release_joint_map(JointOutput::kNormalized);
  Tensor normalised, zeros({2, 22}), lower({2, 22});
  m.to_output(batch.joints, &normalised);
  zeros.zero();
  for (int i = 0; i < 44; ++i) lower[i] = m.lower_rad[i % 22];
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  const auto t = model.train_step(ctx, batch, &rng, [](const std::vector<ParamRef>&) {});
  EXPECT_NEAR(testing::term(t, "joint"), mse_loss<float>(zeros, normalised, nullptr), 1e-6);
  EXPECT_NEAR(testing::term(t, "joint_rad"), mse_loss<float>(lower, batch.joints, nullptr), 1e-6);
}

// Every shipped config but the paper variant (472M parameters; its widths are checked in
// model_config_test.cc) builds its model, of its kind.
TEST(ModelFactoryTest, BuildsEachKindFromTheShippedConfigs) {
  const std::vector<std::pair<const char*, const char*>> configs{
      {"transteleop_compact.yaml", "transteleop"}, {"transteleop_nostn.yaml", "transteleop"},
      {"robotonly.yaml", "robotonly"},             {"teachnet.yaml", "teachnet"},
      {"ganteleop.yaml", "ganteleop"}};
  for (const auto& [name, kind] : configs) {
    ConfigReader root = ConfigReader::load(std::string(TT_SOURCE_DIR) + "/configs/train/" + name);
    ModelConfig c = read_model_config(root);
    root.finish();
    auto model = make_model(c);
    EXPECT_EQ(model->kind(), kind) << name;
    EXPECT_EQ(model->optimizers().size(), c.kind == ModelKind::kGanteleop ? 2u : 1u) << name;
    bool has_stn = false;
    for (auto& p : model->params()) has_stn |= p.name.find("stn.") != std::string::npos;
    EXPECT_EQ(has_stn, c.kind != ModelKind::kTeachNet && c.net.use_stn) << name;
  }
}

}  // namespace
}  // namespace transteleop
