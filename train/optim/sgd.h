// SGD with momentum (PyTorch's form): v = mu v + g (+ weight_decay p);  p -= lr v.
#pragma once

#include <vector>

#include "core/thread_pool.h"
#include "nn/param.h"
#include "train/optim/optimizer.h"

namespace transteleop {

struct SgdOptions {
  double lr = 0.01;
  double momentum = 0.9;
  double weight_decay = 0;
};

class Sgd : public Optimizer {
 public:
  Sgd(std::vector<ParamRef> params, const SgdOptions& options);
  void step(ThreadPool& pool) override;
  void set_lr(double lr) override { options_.lr = lr; }
  double lr() const override { return options_.lr; }
  int64_t steps() const override { return steps_; }
  void set_steps(int64_t steps) override { steps_ = steps; }
  const std::vector<ParamRef>& params() const override { return params_; }
  std::vector<OptimizerState> state() override;  // <name>.momentum_buffer per param

 private:
  std::vector<ParamRef> params_;
  SgdOptions options_;
  std::vector<Tensor> velocity_;
  int64_t steps_ = 0;
};

}  // namespace transteleop
