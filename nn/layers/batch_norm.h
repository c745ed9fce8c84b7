// Batch normalisation over (N, C) features (BatchNorm1d) or (N, C, H, W) maps (BatchNorm2d):
// per channel c, statistics over the batch (and the pixels),
//   train: xhat = (x - mean_B) / sqrt(var_B + eps), var_B biased; running stats
//          r <- (1 - momentum) r + momentum * stat_B, with the unbiased variance (as PyTorch);
//   eval:  xhat = (x - running_mean) / sqrt(running_var + eps);
//   y = gamma * xhat + beta.
#pragma once

#include <vector>

#include "nn/exec_context.h"
#include "nn/layers/activations.h"
#include "nn/param.h"
#include "nn/tensor.h"

namespace transteleop {

template <typename T>
struct BatchNormT {
  explicit BatchNormT(int channels, double eps = 1e-5, double momentum = 0.1);

  int channels;
  double eps, momentum;
  TensorT<T> gamma, beta;              // params: (C), (C)
  TensorT<T> dgamma, dbeta;            // grads, empty until the first backward (nn/param.h)
  TensorT<T> running_mean, running_var;  // buffers (C): updated by training-mode forward

  struct Cache {
    TensorT<T> xhat;    // same shape as x
    TensorT<T> invstd;  // (C): 1 / sqrt(var + eps) of the statistics used
    bool training = true;
  };

  // The activations the output pass can apply itself (the piecewise-linear ones): y = act(z) =
  // z > 0 ? z : slope z for the normalised z, slope 1 (kNone), 0 (kReLU) or kLeakyReLUSlope.
  static constexpr bool fuses(Activation act) { return act != Activation::kTanh; }

  // Not const: a training-mode forward updates the running statistics.
  // act (fuses(act) must hold) is applied in the output pass; xhat is always pre-activation.
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c,
               Activation act = Activation::kNone);
  // act: the forward's; dy is then the gradient of the activated output y, and the
  // activation's derivative (1 where z > 0, its slope elsewhere, with z = gamma xhat + beta
  // recomputed from xhat) is applied on the fly, so no separate activation backward pass runs.
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx,
                Activation act = Activation::kNone);
  std::vector<ParamRefT<T>> params();
  std::vector<ParamRefT<T>> buffers();  // running statistics (grad = nullptr)

 private:
  std::vector<double> stats_;  // (2C + 1) per-channel sums of the current pass (+ the count)
  std::vector<double> mean_;   // (C) training-mode batch mean
};

using BatchNorm = BatchNormT<float>;

}  // namespace transteleop
