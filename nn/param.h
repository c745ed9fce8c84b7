// A parameter as the optimizer, the checkpoint writer and the gradient check see it:
// a name, the values and the gradient of the same size (layers accumulate into grad).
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

template <typename T>
void zero_grads(const std::vector<ParamRefT<T>>& params) {
  for (auto& p : params) p.grad->zero();
}

// The same, each large gradient split over the pool (a step's gradients are the model's size,
// zeroed at every step).
template <typename T>
void zero_grads(const std::vector<ParamRefT<T>>& params, ThreadPool& pool) {
  constexpr int64_t kChunk = int64_t(1) << 16;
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
