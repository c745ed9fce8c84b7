#include "nn/net/patch_discriminator.h"

#include <algorithm>
#include <string>

namespace transteleop {

template <typename T>
PatchDiscriminatorT<T>::PatchDiscriminatorT(const PatchDiscriminatorConfig& c, int in_channels) {
  TT_CHECK(c.channels > 0 && c.layers > 0 && in_channels > 0, "bad discriminator config");
  const Activation lrelu = Activation::kLeakyReLU;
  auto add = [&](const ConvBlockOptions& o) {
    layers_.push_back(std::make_unique<ConvBlockT<T>>(o));
  };
  add({.in = in_channels, .out = c.channels, .kernel = 4, .stride = 2, .pad = 1, .act = lrelu});
  int ch = c.channels;
  for (int k = 1; k < c.layers; ++k) {
    const int next = std::min(1 << k, 8) * c.channels;
    add({.in = ch, .out = next, .kernel = 4, .stride = 2, .pad = 1, .bias = false,
         .batch_norm = true, .act = lrelu});
    ch = next;
  }
  const int next = std::min(1 << c.layers, 8) * c.channels;
  add({.in = ch, .out = next, .kernel = 4, .stride = 1, .pad = 1, .bias = false,
       .batch_norm = true, .act = lrelu});
  add({.in = next, .out = 1, .kernel = 4, .stride = 1, .pad = 1});
}

template <typename T>
const TensorT<T>& PatchDiscriminatorT<T>::forward(ExecContext& ctx, const TensorT<T>& x) {
  const TensorT<T>* y = &x;
  for (auto& l : layers_) y = &l->forward(ctx, *y);
  return *y;
}

template <typename T>
void PatchDiscriminatorT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, TensorT<T>* dx) {
  const TensorT<T>* g = &dy;
  for (int i = int(layers_.size()) - 1; i >= 0; --i) {
    if (i == 0) {
      layers_[0]->backward(ctx, *g, dx);
      break;
    }
    layers_[i]->backward(ctx, *g, &g_a_);
    std::swap(g_a_, g_b_);
    g = &g_b_;
  }
}

template <typename T>
std::vector<ParamRefT<T>> PatchDiscriminatorT<T>::params() {
  std::vector<ParamRefT<T>> p;
  for (size_t i = 0; i < layers_.size(); ++i) append_params("layer" + std::to_string(i) + ".", layers_[i]->params(), &p);
  return p;
}

template <typename T>
std::vector<ParamRefT<T>> PatchDiscriminatorT<T>::buffers() {
  std::vector<ParamRefT<T>> p;
  for (size_t i = 0; i < layers_.size(); ++i) append_params("layer" + std::to_string(i) + ".", layers_[i]->buffers(), &p);
  return p;
}

template class PatchDiscriminatorT<float>;
template class PatchDiscriminatorT<double>;

}  // namespace transteleop
