// A parameter as the optimizer, the checkpoint writer and the gradient check see it:
// a name, the values and the gradient of the same size (layers accumulate into grad).
#pragma once

#include <string>
#include <vector>

#include "train/tensor.h"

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

}  // namespace transteleop
