#include "nn/layers/reflection_pad2d.h"

namespace transteleop {

namespace {
inline int reflect(int i, int n) { return i < 0 ? -i : (i >= n ? 2 * n - 2 - i : i); }

// One output row from input row x (W wide): the reflected left border, the row itself (a
// contiguous copy the compiler vectorises), the reflected right border.
template <typename T>
void pad_row(const T* __restrict x, T* __restrict y, int W, int pad) {
  for (int j = 0; j < pad; ++j) y[j] = x[pad - j];
  for (int j = 0; j < W; ++j) y[pad + j] = x[j];
  for (int j = 0; j < pad; ++j) y[pad + W + j] = x[W - 2 - j];
}
// Its adjoint: adds output-row gradient dy into input-row gradient dx, or (first) writes the
// row's first contribution, which is what adding it to zeros gives.
template <typename T>
void pad_row_backward(const T* __restrict dy, T* __restrict dx, int W, int pad, bool first) {
  if (first)
    for (int j = 0; j < W; ++j) dx[j] = dy[pad + j];
  else
    for (int j = 0; j < W; ++j) dx[j] += dy[pad + j];
  for (int j = 0; j < pad; ++j) dx[pad - j] += dy[j];
  for (int j = 0; j < pad; ++j) dx[W - 2 - j] += dy[pad + W + j];
}
}  // namespace

template <typename T>
void ReflectionPad2dT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y,
                                  Cache* c) const {
  const Shape s = x.shape();
  TT_CHECK(s.rank == 4 && pad < s[2] && pad < s[3], "reflection pad ", pad, " needs an (N, C, H, W)"
           " input larger than the pad, got ", s);
  const int H = s[2], W = s[3], OH = H + 2 * pad, OW = W + 2 * pad;
  y->resize({s[0], s[1], OH, OW});
  c->x_shape = s;
  ctx.pool->parallel_for(int64_t(s[0]) * s[1], [&](int64_t b, int64_t e, int) {
    for (int64_t nc = b; nc < e; ++nc) {
      const T* xp = x.data() + nc * H * W;
      T* yp = y->data() + nc * OH * OW;
      for (int oh = 0; oh < OH; ++oh)
        pad_row(xp + int64_t(reflect(oh - pad, H)) * W, yp + int64_t(oh) * OW, W, pad);
    }
  });
}

template <typename T>
void ReflectionPad2dT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c,
                                   TensorT<T>* dx) const {
  const Shape s = c.x_shape;
  const int H = s[2], W = s[3], OH = H + 2 * pad, OW = W + 2 * pad;
  TT_CHECK(dy.shape() == Shape({s[0], s[1], OH, OW}), "reflection pad backward: dy ", dy.shape());
  dx->resize(s);
  // Output rows in order, as onto a zeroed dx: an input row's first contribution is written, the
  // rest added (rows 1..pad first come from the top border, the others from their own row).
  ctx.pool->parallel_for(int64_t(s[0]) * s[1], [&](int64_t b, int64_t e, int) {
    for (int64_t nc = b; nc < e; ++nc) {
      T* xp = dx->data() + nc * H * W;
      const T* yp = dy.data() + nc * OH * OW;
      for (int oh = 0; oh < OH; ++oh) {
        const int h = oh - pad;
        const bool first = h < 0 || (h < H && (h < 1 || h > pad));
        pad_row_backward(yp + int64_t(oh) * OW, xp + int64_t(reflect(h, H)) * W, W, pad, first);
      }
    }
  });
}

template struct ReflectionPad2dT<float>;
template struct ReflectionPad2dT<double>;

}  // namespace transteleop
