// TrainStep, the step skeleton every model uses: each update zeroes its optimizer's gradients,
// runs the model's part, reduces, then steps, in that order; the step runs in training mode and
// leaves the caller's mode as it found it, also when a part throws.
#include "train/model/train_step.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace transteleop {
namespace {

// An optimizer that records its step in a shared event log.
class RecordingOptimizer : public Optimizer {
 public:
  RecordingOptimizer(std::vector<ParamRef> params, std::string* log)
      : params_(std::move(params)), log_(log) {}
  void step(ThreadPool&) override {
    *log_ += "step;";
    ++steps_;
  }
  void set_lr(double) override {}
  double lr() const override { return 0; }
  const std::vector<ParamRef>& params() const override { return params_; }
  int64_t steps() const override { return steps_; }
  void set_steps(int64_t steps) override { steps_ = steps; }
  std::vector<OptimizerState> state() override { return {}; }

 private:
  std::vector<ParamRef> params_;
  std::string* log_;
  int64_t steps_ = 0;
};

TEST(TrainStepTest, ZeroesThenPartThenReduceThenStep) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Tensor w({3}), dw({3});
  dw.fill(5.f);  // stale gradient of the previous step
  std::string log;
  RecordingOptimizer opt({{"w", &w, &dw}}, &log);
  const GradReducer reduce = [&](const std::vector<ParamRef>& group) {
    ASSERT_EQ(group.size(), 1u);
    log += "reduce dw=" + std::to_string(int((*group[0].grad)[0])) + ";";
  };
  TrainStep step(ctx, reduce);
  const double loss = step.update(opt, [&] {
    log += "part dw=" + std::to_string(int(dw[0])) + ";";
    for (int64_t i = 0; i < dw.size(); ++i) dw[i] += 2.f;  // the backward accumulates
    return 1.5;
  });
  EXPECT_EQ(log, "part dw=0;reduce dw=2;step;");
  EXPECT_EQ(loss, 1.5);
  EXPECT_EQ(opt.steps(), 1);
}

TEST(TrainStepTest, TrainingModeForTheStepAndTheCallersModeAfter) {
  ThreadPool pool(1);
  ExecContext ctx(&pool);
  Tensor w({1}), dw({1});
  std::string log;
  RecordingOptimizer opt({{"w", &w, &dw}}, &log);
  const GradReducer reduce = [](const std::vector<ParamRef>&) {};
  for (bool caller_mode : {false, true}) {
    ctx.training = caller_mode;
    {
      TrainStep step(ctx, reduce);
      EXPECT_TRUE(ctx.training);
      step.update(opt, [&] { EXPECT_TRUE(ctx.training); });
    }
    EXPECT_EQ(ctx.training, caller_mode);
  }
  ctx.training = false;
  EXPECT_THROW(
      {
        TrainStep step(ctx, reduce);
        step.update(opt, [] { throw std::runtime_error("bad batch"); });
      },
      std::runtime_error);
  EXPECT_FALSE(ctx.training) << "a throwing step left the context in training mode";
}

}  // namespace
}  // namespace transteleop
