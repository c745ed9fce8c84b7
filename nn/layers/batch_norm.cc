#include "nn/layers/batch_norm.h"

#include <cmath>

namespace transteleop {

template <typename T>
BatchNormT<T>::BatchNormT(int c, double e, double m) : channels(c), eps(e), momentum(m) {
  gamma.resize({c});
  gamma.fill(T(1));
  beta.resize_zero({c});
  running_mean.resize_zero({c});
  running_var.resize({c});
  running_var.fill(T(1));
}

template <typename T>
std::vector<ParamRefT<T>> BatchNormT<T>::params() {
  return {{"weight", &gamma, &dgamma}, {"bias", &beta, &dbeta}};
}
template <typename T>
std::vector<ParamRefT<T>> BatchNormT<T>::buffers() {
  return {{"running_mean", &running_mean, nullptr}, {"running_var", &running_var, nullptr}};
}

namespace {
// Row reductions in double with 16 independent partial sums: vectorisable (a single accumulator
// is a serial dependency chain the compiler may not reorder), and as accurate as one double sum
// for the whole-network comparison with PyTorch (float partials were measurably worse).
constexpr int kLanes = 16;
template <typename T, typename F>
double row_sum(int64_t n, F&& f) {
  double lanes[kLanes] = {};
  int64_t i = 0;
  for (; i + kLanes <= n; i += kLanes)
    for (int l = 0; l < kLanes; ++l) lanes[l] += f(i + l);
  double s = 0;
  for (int l = 0; l < kLanes; ++l) s += lanes[l];
  for (; i < n; ++i) s += f(i);
  return s;
}

// The per-row passes, as functions of pointers and values so that they vectorise (inside the
// parallel_for lambdas, captured references defeat GCC's vectoriser). y may be x and dx may be dy
// (in place): element i is read before it is written, so there is no dependence across i. The
// selects of the fused activation vectorise only because tt_nn builds with -fno-trapping-math
// (nn/CMakeLists.txt); without it these loops are scalar.
template <typename T>
void normalize_row(int64_t n, const T* x, T* y, T* __restrict xhat, T mean, T inv, T g, T bt, T slope) {
#pragma GCC ivdep
  for (int64_t i = 0; i < n; ++i) {
    const T xh = (x[i] - mean) * inv;
    xhat[i] = xh;
    const T z = g * xh + bt;
    y[i] = z > T(0) ? z : slope * z;
  }
}
// dx = k (dy - a - xhat b)
template <typename T>
void input_grad_row(int64_t n, const T* dy, const T* __restrict xhat, T* dx, T k, T a, T b) {
#pragma GCC ivdep
  for (int64_t i = 0; i < n; ++i) dx[i] = k * (dy[i] - a - xhat[i] * b);
}
// The same with dy through the fused activation: dz = dy where z = g xhat + bt > 0, slope dy elsewhere.
template <typename T>
void input_grad_row_act(int64_t n, const T* dy, const T* __restrict xhat, T* dx, T k, T a, T b, T g, T bt,
                        T slope) {
#pragma GCC ivdep
  for (int64_t i = 0; i < n; ++i) {
    const T d = dy[i];
    const T dz = g * xhat[i] + bt > T(0) ? d : slope * d;
    dx[i] = k * (dz - a - xhat[i] * b);
  }
}

// sum(dz) and sum(dz xhat) over a row, added to *s_dz and *s_dzx, with dz = dy, or with act dy
// through the fused activation; the lanes of row_sum, both sums in one pass.
template <typename T>
void grad_sums_row(int64_t n, const T* __restrict dy, const T* __restrict xhat, T g, T bt, T slope, bool act,
                   double* s_dz, double* s_dzx) {
  // The first block initialises the lanes (0 + d is d): zero-initialised lane arrays had been a
  // `rep stos` per call, a quarter of this function's time on the 6x6 maps' 36-value rows.
  double a[kLanes], b[kLanes];
  auto dz = [=](int64_t i) { return !act || g * xhat[i] + bt > T(0) ? dy[i] : slope * dy[i]; };
  int64_t i = 0;
  double sa = 0, sb = 0;
  if (n >= kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const T d = dz(l);
      a[l] = d;
      b[l] = double(d) * xhat[l];
    }
    for (i = kLanes; i + kLanes <= n; i += kLanes)
      for (int l = 0; l < kLanes; ++l) {
        const T d = dz(i + l);
        a[l] += d;
        b[l] += double(d) * xhat[i + l];
      }
    for (int l = 0; l < kLanes; ++l) sa += a[l], sb += b[l];
  }
  for (; i < n; ++i) {
    const T d = dz(i);
    sa += d;
    sb += double(d) * xhat[i];
  }
  *s_dz += sa;
  *s_dzx += sb;
}

// The slope of the fused activation z > 0 ? z : slope z.
template <typename T>
T fused_slope(Activation act) {
  TT_CHECK(BatchNormT<T>::fuses(act), "batch norm cannot fuse activation ", int(act));
  if (act == Activation::kReLU) return T(0);
  return act == Activation::kLeakyReLU ? T(kLeakyReLUSlope) : T(1);
}

// x viewed as (N, C, S): S = H*W for maps, 1 for features.
int64_t spatial(const Shape& s) {
  int64_t n = 1;
  for (int i = 2; i < s.rank; ++i) n *= s[i];
  return n;
}
}  // namespace

// Training-mode statistics per channel: the sum -> the mean; the centred sum of squares -> the
// variance; then the output pass. With ctx.collective set, each sum spans every rank's samples, so
// the steps run as phases over all channels with an allreduce between them. Without it (a single
// process) each channel runs its three steps back to back in one phase, while its values are still
// in cache (the same sums in the same order, so the same bits; one sweep of the tensor from memory
// instead of three).
template <typename T>
void BatchNormT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c,
                            Activation act) {
  const T post_slope = fused_slope<T>(act);
  const Shape& s = x.shape();
  TT_CHECK((s.rank == 2 || s.rank == 4) && s[1] == channels, "batch norm input ", s,
           " expected (N, ", channels, "[, H, W])");
  const int N = s[0];
  const int64_t S = spatial(s);
  y->resize(s);
  c->xhat.resize(s);
  c->invstd.resize({channels});
  c->training = ctx.training;
  stats_.resize(size_t(channels) + 1);
  mean_.resize(channels);
  const int64_t local_count = int64_t(N) * S;
  int64_t M = local_count;
  auto sum = [&](int64_t ch) {
    double total = 0;
    for (int n = 0; n < N; ++n) {
      const T* xp = x.data() + (int64_t(n) * channels + ch) * S;
      total += row_sum<T>(S, [&](int64_t i) { return xp[i]; });
    }
    stats_[ch] = total;
  };
  auto centred_squares = [&](int64_t ch) {
    const double mean = mean_[ch];
    double sq = 0;
    for (int n = 0; n < N; ++n) {
      const T* xp = x.data() + (int64_t(n) * channels + ch) * S;
      sq += row_sum<T>(S, [&](int64_t i) { return (xp[i] - mean) * (xp[i] - mean); });
    }
    stats_[ch] = sq;
  };
  auto output = [&](int64_t ch) {
    double mean, var;
    if (ctx.training) {
      mean = mean_[ch];
      const double sq = stats_[ch];
      var = sq / M;
      running_mean[ch] = T((1 - momentum) * running_mean[ch] + momentum * mean);
      running_var[ch] = T((1 - momentum) * running_var[ch] + momentum * sq / (M - 1));
    } else {
      mean = running_mean[ch];
      var = running_var[ch];
    }
    const T inv = T(1 / std::sqrt(var + eps));
    c->invstd[ch] = inv;
    const T m = T(mean), g = gamma[ch], bt = beta[ch];
    for (int n = 0; n < N; ++n) {
      const int64_t off = (int64_t(n) * channels + ch) * S;
      normalize_row(S, x.data() + off, y->data() + off, c->xhat.data() + off, m, inv, g, bt, post_slope);
    }
  };
  auto check_count = [&] {
    TT_CHECK(M > 1, "batch norm in training mode needs more than one value per channel, got input ", s);
  };
  if (ctx.training && ctx.collective) {
    ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
      for (int64_t ch = c0; ch < c1; ++ch) sum(ch);
    });
    stats_[channels] = double(local_count);
    ctx.collective->allreduce_sum(stats_.data(), channels + 1);
    M = int64_t(stats_[channels]);
    check_count();
    for (int ch = 0; ch < channels; ++ch) mean_[ch] = stats_[ch] / M;
    ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
      for (int64_t ch = c0; ch < c1; ++ch) centred_squares(ch);
    });
    ctx.collective->allreduce_sum(stats_.data(), channels);
    ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
      for (int64_t ch = c0; ch < c1; ++ch) output(ch);
    });
    return;
  }
  if (ctx.training) check_count();
  ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
    for (int64_t ch = c0; ch < c1; ++ch) {
      if (ctx.training) {
        sum(ch);
        mean_[ch] = stats_[ch] / M;
        centred_squares(ch);
      }
      output(ch);
    }
  });
}

// Train mode: dxhat = gamma dy;  dx = invstd / M * (M dxhat - sum(dxhat) - xhat sum(dxhat xhat)).
// Eval mode: the statistics are constants, dx = gamma invstd dy.
// With ctx.collective the two sums (and M) for dx span every rank, so the sums and the input
// gradient run as two phases with an allreduce between; otherwise each channel runs both back to
// back, as in the forward. dgamma and dbeta take the local sums (the training loop's gradient
// reduction adds the ranks' parameter gradients).
template <typename T>
void BatchNormT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c,
                             TensorT<T>* dx, Activation act) {
  const T post_slope = fused_slope<T>(act);
  const Shape& s = c.xhat.shape();
  TT_CHECK(dy.shape() == s, "batch norm backward: dy ", dy.shape(), " expected ", s);
  ensure_grad(gamma, &dgamma);
  ensure_grad(beta, &dbeta);
  const int N = s[0];
  const int64_t S = spatial(s);
  if (dx) dx->resize(s);
  stats_.resize(2 * size_t(channels) + 1);
  const bool fused = post_slope != T(1);
  int64_t M = int64_t(N) * S;
  auto sums = [&](int64_t ch) {
    const T g = gamma[ch], bt = beta[ch];
    double sum_dy = 0, sum_dy_xhat = 0;
    for (int n = 0; n < N; ++n) {
      const T* d = dy.data() + (int64_t(n) * channels + ch) * S;
      const T* xh = c.xhat.data() + (int64_t(n) * channels + ch) * S;
      grad_sums_row(S, d, xh, g, bt, post_slope, fused, &sum_dy, &sum_dy_xhat);
    }
    dgamma[ch] += T(sum_dy_xhat);
    dbeta[ch] += T(sum_dy);
    stats_[2 * ch] = sum_dy;
    stats_[2 * ch + 1] = sum_dy_xhat;
  };
  auto input_grad = [&](int64_t ch) {
    const T g = gamma[ch], bt = beta[ch], inv = c.invstd[ch];
    // dx = k (dz - a - xhat b); eval mode: a = b = 0 (constant statistics).
    const T k = g * inv;
    const T a = c.training ? T(stats_[2 * ch] / M) : T(0);
    const T b = c.training ? T(stats_[2 * ch + 1] / M) : T(0);
    for (int n = 0; n < N; ++n) {
      const int64_t off = (int64_t(n) * channels + ch) * S;
      if (fused)
        input_grad_row_act(S, dy.data() + off, c.xhat.data() + off, dx->data() + off, k, a, b, g, bt, post_slope);
      else
        input_grad_row(S, dy.data() + off, c.xhat.data() + off, dx->data() + off, k, a, b);
    }
  };
  if (dx && c.training && ctx.collective) {
    ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
      for (int64_t ch = c0; ch < c1; ++ch) sums(ch);
    });
    stats_[2 * channels] = double(M);
    ctx.collective->allreduce_sum(stats_.data(), 2 * channels + 1);
    M = int64_t(stats_[2 * channels]);
    ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
      for (int64_t ch = c0; ch < c1; ++ch) input_grad(ch);
    });
    return;
  }
  ctx.pool->parallel_for(channels, [&](int64_t c0, int64_t c1, int) {
    for (int64_t ch = c0; ch < c1; ++ch) {
      sums(ch);
      if (dx) input_grad(ch);
    }
  });
}

template struct BatchNormT<float>;
template struct BatchNormT<double>;

}  // namespace transteleop
