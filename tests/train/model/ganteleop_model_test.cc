// GanteleopModel: the alternating D and G steps (each optimizer's parameters reduced once,
// before its own step, D first), the adversarial gradient reaching G through D, the generator's
// losses falling on a fixed batch, eval determinism.
#include "train/model/ganteleop_model.h"

#include <gtest/gtest.h>

#include "tests/train/model/model_test_support.h"

namespace transteleop {
namespace {

ModelConfig tiny_config(bool conditional) {
  ModelConfig c = default_model_config(ModelKind::kGanteleop);
  testing::make_tiny(&c.net);
  c.discriminator.channels = 4;
  c.discriminator.conditional = conditional;
  return c;
}

TEST(GanteleopModelTest, ReducerCalledOncePerOptimizerBeforeItsStep) {
  for (bool conditional : {false, true}) {
    GanteleopModel model(tiny_config(conditional));
    Rng rng(1);
    const Batch batch = testing::init_and_draw_batch(&model, 2, &rng);
    testing::expect_reducer_contract(&model, batch);
    testing::CountingReducer r;
    r.model = &model;
    ThreadPool pool(2);
    ExecContext ctx(&pool);
    model.train_step(ctx, batch, &rng, r.fn());
    ASSERT_EQ(r.calls, 2);
    EXPECT_EQ(r.optimizer_of_call, (std::vector<int>{1, 0})) << "D step, then G step";
    ASSERT_EQ(model.optimizers().size(), 2u);
    EXPECT_EQ(model.optimizers()[0]->params()[0].name.rfind("gen.", 0), 0u);
    EXPECT_EQ(model.optimizers()[1]->params()[0].name.rfind("disc.", 0), 0u);
    EXPECT_DOUBLE_EQ(model.optimizers()[0]->lr(), 2e-4);
    EXPECT_DOUBLE_EQ(model.optimizers()[1]->lr(), 2e-4);
  }
}

// Only the adversarial term: G still gets gradients (through D's input gradient).
TEST(GanteleopModelTest, AdversarialGradientReachesTheGenerator) {
  ModelConfig c = tiny_config(false);
  c.loss.recon_weight = 0;
  c.loss.joint_weight = 0;
  GanteleopModel model(c);
  Rng rng(2);
  const Batch batch = testing::init_and_draw_batch(&model, 2, &rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  double dec_out = 0, joint = 0;
  int call = 0;
  const auto t = model.train_step(ctx, batch, &rng, [&](const std::vector<ParamRef>& g) {
    if (call++ == 1)  // the G step
      for (auto& p : g)
        for (int64_t i = 0; i < p.grad->size(); ++i) {
          if (p.name.rfind("gen.dec.out.", 0) == 0) dec_out += std::abs((*p.grad)[i]);
          if (p.name.rfind("gen.joint.fc2.", 0) == 0) joint += std::abs((*p.grad)[i]);
        }
  });
  EXPECT_GT(dec_out, 0);
  EXPECT_EQ(joint, 0);  // the joint head is not on the image path
  EXPECT_NEAR(testing::term(t, "total"), testing::term(t, "gan"), 1e-6);
  for (const char* k : {"d_real", "d_fake", "gan"}) {
    EXPECT_GT(testing::term(t, k), 0.3) << k;  // about log 2 for a fresh D
    EXPECT_LT(testing::term(t, k), 1.5) << k;
  }
}

TEST(GanteleopModelTest, GeneratorLossFallsAndPredictIsDeterministic) {
  GanteleopModel model(tiny_config(false));
  Rng rng(3);
  const Batch batch = testing::init_and_draw_batch(&model, 4, &rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  std::vector<double> hand;
  for (int s = 0; s < 40; ++s) {
    const auto t = model.train_step(ctx, batch, &rng, [](const std::vector<ParamRef>&) {});
    hand.push_back(t[0].value - testing::term(t, "gan"));  // lambda_L1 recon + lambda_joint joint
    ASSERT_TRUE(std::isfinite(testing::term(t, "d_real")) && std::isfinite(testing::term(t, "d_fake")));
  }
  const double last = (hand[37] + hand[38] + hand[39]) / 3;
  EXPECT_LT(last, 0.7 * hand[0]) << hand[0] << " -> " << last;
  std::printf("generator hand loss %.4f -> %.4f\n", hand[0], last);
  testing::expect_deterministic_eval_predict(&model, batch);
}

}  // namespace
}  // namespace transteleop
