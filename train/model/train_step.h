// The training step every model takes, written once. A step runs in training mode (the caller's
// mode is back when it ends) and updates each separately trained network once, through that
// network's optimizer:
//   1. zero the gradients of the optimizer's parameters
//   2. the model's part: its forward, its losses and its backward, accumulating into them
//   3. reduce(those parameters): the local gradients become the global batch's
//   4. the optimizer's step
// A model with one optimizer makes one update; GANteleop makes two, D then G, with the
// generator's forward before both (ganteleop_model.h). A model's train_step reads
//   TrainStep step(ctx, reduce);
//   return step.update(optimizer, [&] { forward; losses; backward; return terms; });
#pragma once

#include <type_traits>

#include "nn/exec_context.h"
#include "train/model/model.h"
#include "train/optim/optimizer.h"

namespace transteleop {

class TrainStep {
 public:
  TrainStep(ExecContext& ctx, const GradReducer& reduce)
      : ctx_(ctx), reduce_(reduce), was_training_(ctx.training) {
    ctx_.training = true;
  }
  ~TrainStep() { ctx_.training = was_training_; }
  TrainStep(const TrainStep&) = delete;
  TrainStep& operator=(const TrainStep&) = delete;

  // Steps 1 to 4 for one optimizer; part() is step 2. Returns what part() returns (its losses).
  template <typename Part>
  auto update(Optimizer& optimizer, Part&& part) {
    zero_grads(optimizer.params(), *ctx_.pool);
    if constexpr (std::is_void_v<std::invoke_result_t<Part&>>) {
      part();
      finish(optimizer);
    } else {
      auto losses = part();
      finish(optimizer);
      return losses;
    }
  }

 private:
  void finish(Optimizer& optimizer) {  // steps 3 and 4
    reduce_(optimizer.params());
    optimizer.step(*ctx_.pool);
  }

  ExecContext& ctx_;
  const GradReducer& reduce_;
  const bool was_training_;
};

}  // namespace transteleop
