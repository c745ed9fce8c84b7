// Inverted dropout: in training, y = x * m / (1 - p) with m ~ Bernoulli(1 - p) drawn from the
// Rng passed in; in eval, y = x. The mask is kept for the backward (dx = dy * m / (1 - p)).
#pragma once

#include <vector>

#include "train/exec_context.h"
#include "train/rng.h"
#include "train/tensor.h"

namespace transteleop {

template <typename T>
struct DropoutT {
  explicit DropoutT(double p_in) : p(p_in) {
    TT_CHECK(p >= 0 && p < 1, "dropout probability must be in [0, 1), got ", p);
  }
  double p;
  struct Cache {
    TensorT<T> scale;  // same shape as x: m / (1 - p), or empty in eval / p = 0
  };
  // The mask is drawn serially from rng (deterministic for a seed, whatever the thread count).
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c, Rng* rng) const {
    y->resize(x.shape());
    if (!ctx.training || p == 0) {
      c->scale.resize(Shape{});
      if (y != &x) std::copy(x.data(), x.data() + x.size(), y->data());
      return;
    }
    c->scale.resize(x.shape());
    const T keep = T(1 / (1 - p));
    // 64 random bits give 4 draws of 16 bits each; p is resolved to 1/65536.
    const uint32_t threshold = static_cast<uint32_t>(p * 65536.0);
    for (int64_t i = 0; i < x.size(); i += 4) {
      uint64_t bits = rng->next_u64();
      for (int64_t j = i; j < std::min<int64_t>(i + 4, x.size()); ++j, bits >>= 16)
        c->scale[j] = (bits & 0xffff) >= threshold ? keep : T(0);
    }
    for (int64_t i = 0; i < x.size(); ++i) (*y)[i] = x[i] * c->scale[i];
  }
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const {
    dx->resize(dy.shape());
    if (c.scale.size() == 0) {
      if (dx != &dy) std::copy(dy.data(), dy.data() + dy.size(), dx->data());
      return;
    }
    TT_CHECK(c.scale.size() == dy.size(), "dropout backward: dy ", dy.shape());
    for (int64_t i = 0; i < dy.size(); ++i) (*dx)[i] = dy[i] * c.scale[i];
  }
};

using Dropout = DropoutT<float>;

}  // namespace transteleop
