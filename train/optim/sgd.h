// SGD with momentum (PyTorch's form): v = mu v + g (+ weight_decay p);  p -= lr v.
#pragma once

#include <vector>

#include "train/param.h"
#include "train/thread_pool.h"

namespace transteleop {

struct SgdOptions {
  double lr = 0.01;
  double momentum = 0.9;
  double weight_decay = 0;
};

class Sgd {
 public:
  Sgd(std::vector<ParamRef> params, const SgdOptions& options);
  void step(ThreadPool& pool);
  void set_lr(double lr) { options_.lr = lr; }
  double lr() const { return options_.lr; }

 private:
  std::vector<ParamRef> params_;
  SgdOptions options_;
  std::vector<Tensor> velocity_;
};

}  // namespace transteleop
