// Pointwise activations, any shape. Each keeps what its derivative needs:
//   ReLU       y = max(x, 0)              dy/dx = [y > 0]
//   LeakyReLU  y = x > 0 ? x : a x        dy/dx = x > 0 ? 1 : a
//   Tanh       y = tanh(x)                dy/dx = 1 - y^2
//   Sigmoid    y = 1 / (1 + e^-x)         dy/dx = y (1 - y)
// y and dx may alias x and dy respectively (in-place use is allowed).
// Activation names the one a block applies after its layer; activation_forward and
// activation_backward run it through these layers (BatchNorm fuses the piecewise-linear ones into
// its own passes, batch_norm.h).
#pragma once

#include <cmath>

#include "nn/exec_context.h"
#include "nn/tensor.h"

namespace transteleop {

namespace detail {
// Applies f(i) for i in [0, n) across the pool.
template <typename F>
void pointwise(ExecContext& ctx, int64_t n, F&& f) {
  ctx.pool->parallel_for(n, [&](int64_t b, int64_t e, int) {
    for (int64_t i = b; i < e; ++i) f(i);
  }, 16384);
}
}  // namespace detail

template <typename T>
struct ReLUT {
  struct Cache {
    const TensorT<T>* y = nullptr;
  };
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
    y->resize(x.shape());
    detail::pointwise(ctx, x.size(), [&](int64_t i) { (*y)[i] = x[i] > T(0) ? x[i] : T(0); });
    c->y = y;
  }
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const {
    dx->resize(dy.shape());
    detail::pointwise(ctx, dy.size(), [&](int64_t i) { (*dx)[i] = (*c.y)[i] > T(0) ? dy[i] : T(0); });
  }
};

template <typename T>
struct LeakyReLUT {
  explicit LeakyReLUT(double slope_in = 0.2) : slope(slope_in) {}
  double slope;
  // With slope > 0 the sign of y is the sign of x, so y suffices (and allows in-place use).
  struct Cache {
    const TensorT<T>* y = nullptr;
  };
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
    TT_CHECK(slope > 0, "leaky relu slope must be > 0, got ", slope);
    y->resize(x.shape());
    const T a = T(slope);
    detail::pointwise(ctx, x.size(), [&](int64_t i) { (*y)[i] = x[i] > T(0) ? x[i] : a * x[i]; });
    c->y = y;
  }
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const {
    dx->resize(dy.shape());
    const T a = T(slope);
    detail::pointwise(ctx, dy.size(),
                      [&](int64_t i) { (*dx)[i] = (*c.y)[i] > T(0) ? dy[i] : a * dy[i]; });
  }
};

template <typename T>
struct TanhT {
  struct Cache {
    const TensorT<T>* y = nullptr;
  };
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
    y->resize(x.shape());
    detail::pointwise(ctx, x.size(), [&](int64_t i) { (*y)[i] = std::tanh(x[i]); });
    c->y = y;
  }
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const {
    dx->resize(dy.shape());
    detail::pointwise(ctx, dy.size(), [&](int64_t i) {
      const T y = (*c.y)[i];
      (*dx)[i] = dy[i] * (T(1) - y * y);
    });
  }
};

template <typename T>
struct SigmoidT {
  struct Cache {
    const TensorT<T>* y = nullptr;
  };
  void forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
    y->resize(x.shape());
    detail::pointwise(ctx, x.size(), [&](int64_t i) { (*y)[i] = T(1) / (T(1) + std::exp(-x[i])); });
    c->y = y;
  }
  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const {
    dx->resize(dy.shape());
    detail::pointwise(ctx, dy.size(), [&](int64_t i) {
      const T y = (*c.y)[i];
      (*dx)[i] = dy[i] * y * (T(1) - y);
    });
  }
};

using ReLU = ReLUT<float>;
using LeakyReLU = LeakyReLUT<float>;
using Tanh = TanhT<float>;
using Sigmoid = SigmoidT<float>;

// kLeakyReLU is LeakyReLU(kLeakyReLUSlope), pix2pix's and the release's slope.
enum class Activation { kNone, kReLU, kLeakyReLU, kTanh };
constexpr double kLeakyReLUSlope = 0.2;

// y = act(y), in place.
template <typename T>
void activation_forward(ExecContext& ctx, Activation a, TensorT<T>* y) {
  switch (a) {
    case Activation::kNone:
      return;
    case Activation::kReLU: {
      typename ReLUT<T>::Cache c;
      return ReLUT<T>{}.forward(ctx, *y, y, &c);
    }
    case Activation::kLeakyReLU: {
      typename LeakyReLUT<T>::Cache c;
      return LeakyReLUT<T>(kLeakyReLUSlope).forward(ctx, *y, y, &c);
    }
    case Activation::kTanh: {
      typename TanhT<T>::Cache c;
      return TanhT<T>{}.forward(ctx, *y, y, &c);
    }
  }
}

// The gradient before the activation, given y = act(x) and dy: written into *g and returned, or,
// for kNone, dy itself is returned (no copy). g may alias dy.
template <typename T>
const TensorT<T>& activation_backward(ExecContext& ctx, Activation a, const TensorT<T>& y,
                                      const TensorT<T>& dy, TensorT<T>* g) {
  switch (a) {
    case Activation::kNone:
      return dy;
    case Activation::kReLU:
      ReLUT<T>{}.backward(ctx, dy, typename ReLUT<T>::Cache{&y}, g);
      return *g;
    case Activation::kLeakyReLU:
      LeakyReLUT<T>(kLeakyReLUSlope).backward(ctx, dy, typename LeakyReLUT<T>::Cache{&y}, g);
      return *g;
    case Activation::kTanh:
      TanhT<T>{}.backward(ctx, dy, typename TanhT<T>::Cache{&y}, g);
      return *g;
  }
  return dy;
}

}  // namespace transteleop
