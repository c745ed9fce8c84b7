// RobotonlyModel: encoder + joint module on the robot image, no decoder.
#include "train/model/robotonly_model.h"

#include <gtest/gtest.h>

#include "tests/train/model/model_test_support.h"

namespace transteleop {
namespace {

ModelConfig tiny_config() {
  ModelConfig c = default_model_config(ModelKind::kRobotonly);
  testing::make_tiny(&c.net);
  return c;
}

TEST(RobotonlyModelTest, LossFallsOnAFixedBatch) {
  RobotonlyModel model(tiny_config());
  Rng rng(1);
  const Batch batch = testing::init_and_draw_batch(&model, 4, &rng);
  const auto totals = testing::expect_loss_falls(&model, batch, 30, 0.5);
  std::printf("total %.4f -> %.4f\n", totals.front(), totals.back());
}

TEST(RobotonlyModelTest, NoDecoderAndReducerContract) {
  RobotonlyModel model(tiny_config());
  Rng rng(2);
  model.init(&rng);
  for (auto& p : model.params()) {
    EXPECT_NE(p.name.rfind("dec.", 0), 0u) << p.name;
    EXPECT_NE(p.name.rfind("stn.", 0), 0u) << p.name;  // no STN by default
  }
  const Batch batch = testing::random_batch(2, &rng);
  testing::expect_reducer_contract(&model, batch);
}

TEST(RobotonlyModelTest, PredictsFromTheRobotImage) {
  RobotonlyModel model(tiny_config());
  Rng rng(3);
  Batch batch = testing::init_and_draw_batch(&model, 3, &rng);
  testing::expect_deterministic_eval_predict(&model, batch);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  ctx.training = false;
  Tensor before;
  before.copy_from(model.predict_joints(ctx, batch));
  batch.human.fill(1.f);  // the human image is not read
  const Tensor& same = model.predict_joints(ctx, batch);
  for (int64_t i = 0; i < before.size(); ++i) ASSERT_EQ(same[i], before[i]);
  for (int64_t i = 0; i < batch.robot.size(); ++i) batch.robot[i] = -batch.robot[i];
  const Tensor& other = model.predict_joints(ctx, batch);
  double diff = 0;
  for (int64_t i = 0; i < before.size(); ++i) diff += std::abs(other[i] - before[i]);
  EXPECT_GT(diff, 0);
}

}  // namespace
}  // namespace transteleop
