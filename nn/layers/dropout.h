// Inverted dropout: in training, y = x * m / (1 - p) with m ~ Bernoulli(1 - p); in eval, y = x.
// The mask is kept for the backward (dx = dy * m / (1 - p)).
// Masks are per sample: one draw from the Rng passed in gives the call's key, and sample n's mask
// comes from a SplitMix64 stream keyed by (key, ctx.sample_offset + n), its position in the
// global batch. So the masks are the same whether one process holds the whole batch or several
// ranks hold slices of it (same seed, same key on every rank).
#pragma once

#include <vector>

#include "core/rng.h"
#include "nn/exec_context.h"
#include "nn/tensor.h"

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
  // Deterministic for a seed, whatever the thread or rank count.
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
    const uint64_t key = rng->next_u64();
    const int64_t samples = x.dim(0), per_sample = x.size() / samples;
    T* const scale = c->scale.data();
    const T* const xd = x.data();
    T* const yd = y->data();
    const int64_t offset = ctx.sample_offset;
    ctx.pool->parallel_for(samples, [=](int64_t n0, int64_t n1, int) {
      for (int64_t n = n0; n < n1; ++n) {
        uint64_t state = mix64(key ^ mix64(uint64_t(offset + n)));
        T* m = scale + n * per_sample;
        for (int64_t i = 0; i < per_sample; i += 4) {
          uint64_t bits = splitmix64(state);
          for (int64_t j = i; j < std::min<int64_t>(i + 4, per_sample); ++j, bits >>= 16)
            m[j] = (bits & 0xffff) >= threshold ? keep : T(0);
        }
        for (int64_t i = n * per_sample; i < (n + 1) * per_sample; ++i) yd[i] = xd[i] * scale[i];
      }
    });
  }
  // SplitMix64 (Steele et al.): advances *state and returns the next 64 random bits.
  static uint64_t splitmix64(uint64_t& state) {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  static uint64_t mix64(uint64_t value) { return splitmix64(value); }

  void backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c, TensorT<T>* dx) const {
    dx->resize(dy.shape());
    if (c.scale.size() == 0) {
      if (dx != &dy) std::copy(dy.data(), dy.data() + dy.size(), dx->data());
      return;
    }
    TT_CHECK(c.scale.size() == dy.size(), "dropout backward: dy ", dy.shape());
    const T* const d = dy.data();
    const T* const scale = c.scale.data();
    T* const out = dx->data();
    ctx.pool->parallel_for(dy.size(), [=](int64_t b, int64_t e, int) {
      for (int64_t i = b; i < e; ++i) out[i] = d[i] * scale[i];
    }, 16384);
  }
};

using Dropout = DropoutT<float>;

}  // namespace transteleop
