#include "train/optim/sgd.h"

namespace transteleop {

Sgd::Sgd(std::vector<ParamRef> params, const SgdOptions& options)
    : params_(std::move(params)), options_(options) {
  TT_CHECK(options.lr > 0 && options.momentum >= 0, "bad SGD options");
  allocate_grads(params_);  // step() reads every gradient, touched by a backward or not
  for (auto& p : params_) {
    velocity_.emplace_back(p.value->shape());
    velocity_.back().zero();
  }
}

void Sgd::step(ThreadPool& pool) {
  ++steps_;
  const float lr = float(options_.lr), mu = float(options_.momentum);
  const float wd = float(options_.weight_decay);
  for (size_t k = 0; k < params_.size(); ++k) {
    float* p = params_[k].value->data();
    const float* g = params_[k].grad->data();
    float* v = velocity_[k].data();
    pool.parallel_for(params_[k].value->size(), [&](int64_t b, int64_t e, int) {
      for (int64_t i = b; i < e; ++i) {
        v[i] = mu * v[i] + g[i] + wd * p[i];
        p[i] -= lr * v[i];
      }
    }, 32768);
  }
}

std::vector<OptimizerState> Sgd::state() {
  std::vector<OptimizerState> out;
  for (size_t k = 0; k < params_.size(); ++k)
    out.push_back({params_[k].name + ".momentum_buffer", &velocity_[k]});
  return out;
}

}  // namespace transteleop
