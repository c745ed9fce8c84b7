// Validation metrics of the training loop, over every frame seen: the mean absolute joint error
// (rad, over frames and joints) and the fraction of frames whose maximum absolute joint error is
// below a threshold (docs/paper_facts.md §5 (a); the loop reports it at 0.2 rad).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "nn/tensor.h"

namespace transteleop {

class ValMetrics {
 public:
  // pred, target: (N, J) rad.
  void add(const Tensor& pred, const Tensor& target) {
    TT_CHECK(pred.shape() == target.shape() && pred.rank() == 2, "val metrics: prediction ",
             pred.shape(), " vs target ", target.shape());
    const int N = pred.dim(0), J = pred.dim(1);
    for (int n = 0; n < N; ++n) {
      double worst = 0;
      for (int j = 0; j < J; ++j) {
        const double e = std::abs(double(pred[int64_t(n) * J + j]) - target[int64_t(n) * J + j]);
        sum_abs_ += e;
        worst = std::max(worst, e);
      }
      max_error_.push_back(worst);
    }
    values_ += int64_t(N) * J;
  }
  int64_t frames() const { return int64_t(max_error_.size()); }
  double mean_abs_error_rad() const { return values_ ? sum_abs_ / double(values_) : NAN; }
  double fraction_max_below(double threshold_rad) const {
    if (max_error_.empty()) return NAN;
    return double(std::count_if(max_error_.begin(), max_error_.end(),
                                [&](double e) { return e < threshold_rad; })) /
           double(max_error_.size());
  }

 private:
  double sum_abs_ = 0;
  int64_t values_ = 0;
  std::vector<double> max_error_;  // per frame
};

}  // namespace transteleop
