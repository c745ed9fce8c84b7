// Parameter initialisation of the release (docs/paper_facts.md §1): conv and linear weights
// N(0, 0.02), biases 0, batch-norm gamma N(1, 0.02) and beta 0.
#pragma once

#include "core/rng.h"
#include "nn/param.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
void init_normal(TensorT<T>* t, double mean, double stddev, Rng* rng) {
  for (int64_t i = 0; i < t->size(); ++i) (*t)[i] = T(rng->normal(mean, stddev));
}

// Weights of conv/linear layers.
template <typename T>
void init_weight(TensorT<T>* w, Rng* rng) {
  init_normal(w, 0.0, 0.02, rng);
}
// Batch-norm scale.
template <typename T>
void init_bn_gamma(TensorT<T>* gamma, Rng* rng) {
  init_normal(gamma, 1.0, 0.02, rng);
}

}  // namespace transteleop
