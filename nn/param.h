// A parameter as the optimizer, the checkpoint writer and the gradient check see it:
// a name, the values and the gradient of the same size (layers accumulate into grad).
// Gradient storage is made when training asks for it: a layer holds no gradient memory until its
// first backward, zero_grads or allocate_grads (an optimizer's constructor calls it), so a
// forward-only user (an inference engine) carries none.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "core/thread_pool.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct ParamRefT {
  std::string name;
  TensorT<T>* value;
  TensorT<T>* grad;
};
using ParamRef = ParamRefT<float>;

template <typename T>
void append_params(const std::string& prefix, std::vector<ParamRefT<T>> from,
                   std::vector<ParamRefT<T>>* to) {
  for (auto& p : from) to->push_back({prefix + p.name, p.value, p.grad});
}

// Sizes *grad like value, zeroed, unless it already is (then its values are kept: the layers
// accumulate into it).
template <typename T>
void ensure_grad(const TensorT<T>& value, TensorT<T>* grad) {
  if (grad->shape() != value.shape()) grad->resize_zero(value.shape());
}

// Every parameter's gradient sized as its value (zero where newly made).
template <typename T>
void allocate_grads(const std::vector<ParamRefT<T>>& params) {
  for (auto& p : params) ensure_grad(*p.value, p.grad);
}

template <typename T>
void zero_grads(const std::vector<ParamRefT<T>>& params) {
  allocate_grads(params);
  for (auto& p : params) p.grad->zero();
}

// The same, each large gradient split over the pool (a step's gradients are the model's size,
// zeroed at every step).
template <typename T>
void zero_grads(const std::vector<ParamRefT<T>>& params, ThreadPool& pool) {
  constexpr int64_t kChunk = int64_t(1) << 16;
  allocate_grads(params);
  for (auto& p : params) {
    T* g = p.grad->data();
    if (p.grad->size() < 2 * kChunk) {
      p.grad->zero();
      continue;
    }
    pool.parallel_for(p.grad->size(), [g](int64_t b, int64_t e, int) { std::fill(g + b, g + e, T(0)); }, kChunk);
  }
}

}  // namespace transteleop
