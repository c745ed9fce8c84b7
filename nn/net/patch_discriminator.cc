#include "nn/net/patch_discriminator.h"

#include <algorithm>
#include <string>

namespace transteleop {

template <typename T>
PatchDiscriminatorT<T>::PatchDiscriminatorT(const PatchDiscriminatorConfig& c, int in_channels) {
  TT_CHECK(c.channels > 0 && c.layers > 0 && in_channels > 0, "bad discriminator config");
  const double lrelu = 0.2;
  layers_.push_back(std::make_unique<ConvUnitT<T>>(in_channels, c.channels, 4, 2, 1, true, false, lrelu));
  int ch = c.channels;
  for (int k = 1; k < c.layers; ++k) {
    const int next = std::min(1 << k, 8) * c.channels;
    layers_.push_back(std::make_unique<ConvUnitT<T>>(ch, next, 4, 2, 1, false, true, lrelu));
    ch = next;
  }
  const int next = std::min(1 << c.layers, 8) * c.channels;
  layers_.push_back(std::make_unique<ConvUnitT<T>>(ch, next, 4, 1, 1, false, true, lrelu));
  layers_.push_back(std::make_unique<ConvUnitT<T>>(next, 1, 4, 1, 1, true, false, 1.0));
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
