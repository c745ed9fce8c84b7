// Step learning-rate schedule: lr(epoch) = base_lr * gamma^floor(epoch / step_epochs)
// (the paper: x0.1 every 30 epochs).
#pragma once

#include <cmath>

#include "core/error.h"

namespace transteleop {

struct StepLr {
  StepLr(double base_lr_in, int step_epochs_in, double gamma_in)
      : base_lr(base_lr_in), step_epochs(step_epochs_in), gamma(gamma_in) {
    TT_CHECK(base_lr > 0 && step_epochs > 0 && gamma > 0, "bad step schedule");
  }
  double base_lr;
  int step_epochs;
  double gamma;
  double lr(int epoch) const { return base_lr * std::pow(gamma, epoch / step_epochs); }
};

}  // namespace transteleop
