// The gradient of a data-parallel step: every rank holds B / R samples of the global batch and
// its loss is the mean over them, so the sum of the R ranks' gradients divided by R is the
// gradient of the global batch mean. The models call it between backward and the optimizer step
// (Model::train_step's GradReducer).
#pragma once

#include <vector>

#include "nn/collective.h"
#include "train/model/model.h"

namespace transteleop {

class GradientAverage {
 public:
  // `collective` null: one process, the gradients are left as they are.
  explicit GradientAverage(Collective* collective) : collective_(collective) {}

  // Replaces every params[k].grad with its mean over the ranks: all gradients are packed into
  // one buffer, so that a step costs one all-reduce.
  void operator()(const std::vector<ParamRef>& params);

  // For Model::train_step; refers to this object.
  GradReducer reducer() {
    return [this](const std::vector<ParamRef>& params) { (*this)(params); };
  }

 private:
  Collective* collective_ = nullptr;
  std::vector<float> flat_;  // every gradient, in params order; kept between steps
};

}  // namespace transteleop
