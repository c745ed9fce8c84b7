// Adam (Kingma & Ba; PyTorch's update): for each parameter p with gradient g, step t >= 1,
//   m = b1 m + (1 - b1) g,   v = b2 v + (1 - b2) g^2,
//   p -= lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps)      (+ weight_decay * p in g).
// The paper's settings: lr 0.002, betas (0.5, 0.999).
#pragma once

#include <vector>

#include "core/thread_pool.h"
#include "nn/param.h"
#include "train/optim/optimizer.h"

namespace transteleop {

struct AdamOptions {
  double lr = 0.002;
  double beta1 = 0.5, beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0;
};

class Adam : public Optimizer {
 public:
  Adam(std::vector<ParamRef> params, const AdamOptions& options);
  void step(ThreadPool& pool) override;  // uses the gradients as they are; does not zero them
  void set_lr(double lr) override { options_.lr = lr; }
  double lr() const override { return options_.lr; }
  int64_t steps() const override { return t_; }
  void set_steps(int64_t steps) override { t_ = steps; }
  const std::vector<ParamRef>& params() const override { return params_; }
  std::vector<OptimizerState> state() override;  // <name>.exp_avg, <name>.exp_avg_sq per param

 private:
  std::vector<ParamRef> params_;
  AdamOptions options_;
  std::vector<Tensor> m_, v_;  // first and second moments, one per parameter
  int64_t t_ = 0;
};

}  // namespace transteleop
