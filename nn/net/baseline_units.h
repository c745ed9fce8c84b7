// The layer units of the baselines (TeachNet, the PatchGAN discriminator), templated on the
// scalar so the whole baseline networks can be gradient-checked in double:
//   ConvUnit    Conv2d -> [BatchNorm2d] -> act        x (N, Cin, H, W) -> y (N, Cout, OH, OW)
//   LinearUnit  Linear -> [BatchNorm1d] -> act        x (N, in) -> y (N, out)
// act(z) = z > 0 ? z : slope * z: slope 0 = ReLU, 0.2 = LeakyReLU(0.2), 1 = none.
// Parameter names follow PyTorch modules: conv.weight, bn.weight, bn.running_mean, ...
#pragma once

#include <string>
#include <vector>

#include "nn/exec_context.h"
#include "nn/init.h"
#include "nn/layers/batch_norm.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/linear.h"
#include "nn/param.h"

namespace transteleop {

namespace detail {
// y = act(z) in place (no BN to fuse it into).
template <typename T>
void leaky_forward(TensorT<T>* y, T slope) {
  if (slope == T(1)) return;
  for (int64_t i = 0; i < y->size(); ++i)
    if ((*y)[i] < T(0)) (*y)[i] *= slope;
}
// g = dy * act'(z), from y = act(z): the sign of y is the sign of z for slope > 0, and y > 0
// iff z > 0 for slope 0.
template <typename T>
void leaky_backward(const TensorT<T>& y, const TensorT<T>& dy, T slope, TensorT<T>* g) {
  g->resize(dy.shape());
  for (int64_t i = 0; i < dy.size(); ++i) (*g)[i] = y[i] > T(0) ? dy[i] : slope * dy[i];
}

// The layer -> [BN] -> act chain shared by both units; Layer is Conv2dT or LinearT.
template <typename T, typename Layer>
struct LayerBnAct {
  LayerBnAct(Layer layer_in, int features, bool batch_norm, double slope_in)
      : layer(std::move(layer_in)), has_bn(batch_norm), bn(features), slope(T(slope_in)) {}

  Layer layer;
  bool has_bn;
  BatchNormT<T> bn;
  T slope;

  const TensorT<T>& forward(ExecContext& ctx, const TensorT<T>& x) {
    if (has_bn) {
      layer.forward(ctx, x, &z_, &layer_cache_);
      bn.forward(ctx, z_, &y_, &bn_cache_, slope);  // BN with the activation fused
    } else {
      layer.forward(ctx, x, &y_, &layer_cache_);
      leaky_forward(&y_, slope);
    }
    return y_;
  }
  // Writes dx (skipped when null), adds into the parameter gradients.
  void backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx) {
    const TensorT<T>* g = &dy;
    if (slope != T(1)) {
      leaky_backward(y_, dy, slope, &g_);
      g = &g_;
    }
    if (has_bn) {
      bn.backward(ctx, *g, bn_cache_, &g_);
      g = &g_;
    }
    layer.backward(ctx, *g, layer_cache_, dx);
  }
  std::vector<ParamRefT<T>> params(const std::string& layer_name) {
    std::vector<ParamRefT<T>> p;
    append_params(layer_name + ".", layer.params(), &p);
    if (has_bn) append_params("bn.", bn.params(), &p);
    return p;
  }
  std::vector<ParamRefT<T>> buffers() {
    std::vector<ParamRefT<T>> p;
    if (has_bn) append_params("bn.", bn.buffers(), &p);
    return p;
  }
  const TensorT<T>& output() const { return y_; }

 private:
  TensorT<T> z_, y_, g_;  // layer output, unit output, gradient scratch (same shapes)
  typename Layer::Cache layer_cache_;
  typename BatchNormT<T>::Cache bn_cache_;
};
}  // namespace detail

template <typename T>
struct ConvUnitT : detail::LayerBnAct<T, Conv2dT<T>> {
  ConvUnitT(int cin, int cout, int kernel, int stride, int pad, bool bias, bool batch_norm,
            double slope)
      : detail::LayerBnAct<T, Conv2dT<T>>(Conv2dT<T>(cin, cout, kernel, stride, pad, bias), cout,
                                          batch_norm, slope) {}
  std::vector<ParamRefT<T>> params() { return detail::LayerBnAct<T, Conv2dT<T>>::params("conv"); }
};

template <typename T>
struct LinearUnitT : detail::LayerBnAct<T, LinearT<T>> {
  LinearUnitT(int in, int out, bool batch_norm, double slope)
      : detail::LayerBnAct<T, LinearT<T>>(LinearT<T>(in, out, true), out, batch_norm, slope) {}
  std::vector<ParamRefT<T>> params() { return detail::LayerBnAct<T, LinearT<T>>::params("fc"); }
};

// docs/paper_facts.md §1 init by parameter name: BN weights N(1, 0.02), biases 0, other weights
// N(0, 0.02).
template <typename T>
void init_release_params(const std::vector<ParamRefT<T>>& params, Rng* rng) {
  for (auto& p : params) {
    const std::string& n = p.name;
    const bool is_bias = n.ends_with("bias");
    if (is_bias)
      p.value->zero();
    else if (n.find("bn.") != std::string::npos)
      init_bn_gamma(p.value, rng);
    else
      init_weight(p.value, rng);
  }
}

}  // namespace transteleop
