#include "train/optim/adam.h"

#include <cmath>

namespace transteleop {

Adam::Adam(std::vector<ParamRef> params, const AdamOptions& options)
    : params_(std::move(params)), options_(options) {
  TT_CHECK(options.lr > 0 && options.beta1 >= 0 && options.beta1 < 1 && options.beta2 >= 0 &&
               options.beta2 < 1 && options.eps > 0,
           "bad Adam options");
  allocate_grads(params_);  // step() reads every gradient, touched by a backward or not
  for (auto& p : params_) {
    m_.emplace_back(p.value->shape());
    m_.back().zero();
    v_.emplace_back(p.value->shape());
    v_.back().zero();
  }
}

namespace {
// One chunk of the update. Four distinct arrays and scalars by value: the loop vectorises (with
// sqrt free of errno, see train/CMakeLists.txt).
void adam_update(int64_t n, float* __restrict p, const float* __restrict g, float* __restrict m,
                 float* __restrict v, float lr, float b1, float b2, float c1, float c2, float eps, float wd) {
  for (int64_t i = 0; i < n; ++i) {
    const float gi = g[i] + wd * p[i];
    const float mi = b1 * m[i] + (1 - b1) * gi;
    const float vi = b2 * v[i] + (1 - b2) * gi * gi;
    m[i] = mi;
    v[i] = vi;
    p[i] -= lr * (mi * c1) / (std::sqrt(vi * c2) + eps);
  }
}
}  // namespace

void Adam::step(ThreadPool& pool) {
  ++t_;
  const float b1 = float(options_.beta1), b2 = float(options_.beta2);
  const float c1 = float(1 / (1 - std::pow(options_.beta1, double(t_))));
  const float c2 = float(1 / (1 - std::pow(options_.beta2, double(t_))));
  const float lr = float(options_.lr), eps = float(options_.eps), wd = float(options_.weight_decay);
  for (size_t k = 0; k < params_.size(); ++k) {
    float* const p = params_[k].value->data();
    const float* const g = params_[k].grad->data();
    float* const m = m_[k].data();
    float* const v = v_[k].data();
    pool.parallel_for(params_[k].value->size(), [&](int64_t b, int64_t e, int) {
      adam_update(e - b, p + b, g + b, m + b, v + b, lr, b1, b2, c1, c2, eps, wd);
    }, 32768);
  }
}

std::vector<OptimizerState> Adam::state() {
  std::vector<OptimizerState> out;
  for (size_t k = 0; k < params_.size(); ++k) {
    out.push_back({params_[k].name + ".exp_avg", &m_[k]});
    out.push_back({params_[k].name + ".exp_avg_sq", &v_[k]});
  }
  return out;
}

}  // namespace transteleop
