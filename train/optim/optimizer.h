// What the training loop, the learning-rate schedule and the checkpoint writer need of an
// optimizer, whichever it is: a step, the learning rate, and its whole state as named tensors
// (so a checkpoint can save and restore it exactly).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/thread_pool.h"
#include "nn/param.h"

namespace transteleop {

struct OptimizerState {
  std::string name;  // "<param name>.<slot>", e.g. "enc.0.conv.weight.exp_avg"
  Tensor* tensor;    // same shape as its parameter
};

class Optimizer {
 public:
  virtual ~Optimizer() = default;
  virtual void step(ThreadPool& pool) = 0;  // uses the gradients as they are; does not zero them
  virtual void set_lr(double lr) = 0;
  virtual double lr() const = 0;
  virtual const std::vector<ParamRef>& params() const = 0;
  // Steps taken so far (Adam's bias correction uses it); restored by set_steps.
  virtual int64_t steps() const = 0;
  virtual void set_steps(int64_t steps) = 0;
  // Every state tensor (moments, velocities), in a fixed order.
  virtual std::vector<OptimizerState> state() = 0;
};

}  // namespace transteleop
