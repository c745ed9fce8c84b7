#include "train/loop/gradient_average.h"

#include <algorithm>

namespace transteleop {

void GradientAverage::operator()(const std::vector<ParamRef>& params) {
  if (!collective_) return;
  int64_t n = 0;
  for (auto& p : params) n += p.grad->size();
  flat_.resize(size_t(n));
  int64_t at = 0;
  for (auto& p : params) {
    std::copy(p.grad->data(), p.grad->data() + p.grad->size(), flat_.data() + at);
    at += p.grad->size();
  }
  collective_->allreduce_sum(flat_.data(), n);
  const float inv = 1.0f / float(collective_->size());
  at = 0;
  for (auto& p : params) {
    for (int64_t i = 0; i < p.grad->size(); ++i) (*p.grad)[i] = flat_[size_t(at + i)] * inv;
    at += p.grad->size();
  }
}

}  // namespace transteleop
