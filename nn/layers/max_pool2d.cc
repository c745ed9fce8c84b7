#include "nn/layers/max_pool2d.h"

namespace transteleop {

template <typename T>
void MaxPool2dT<T>::forward(ExecContext& ctx, const TensorT<T>& x, TensorT<T>* y, Cache* c) const {
  const Shape s = x.shape();
  TT_CHECK(s.rank == 4 && s[2] >= kernel && s[3] >= kernel, "max pool ", kernel, " input ", s);
  const int H = s[2], W = s[3], OH = (H - kernel) / stride + 1, OW = (W - kernel) / stride + 1;
  y->resize({s[0], s[1], OH, OW});
  c->x_shape = s;
  c->argmax.resize(y->size());
  ctx.pool->parallel_for(int64_t(s[0]) * s[1], [&](int64_t b, int64_t e, int) {
    for (int64_t nc = b; nc < e; ++nc) {
      const T* xp = x.data() + nc * H * W;
      for (int oh = 0; oh < OH; ++oh)
        for (int ow = 0; ow < OW; ++ow) {
          int best = (oh * stride) * W + ow * stride;
          for (int i = 0; i < kernel; ++i)
            for (int j = 0; j < kernel; ++j) {
              const int idx = (oh * stride + i) * W + ow * stride + j;
              if (xp[idx] > xp[best]) best = idx;
            }
          const int64_t o = nc * OH * OW + oh * OW + ow;
          (*y)[o] = xp[best];
          c->argmax[o] = best;
        }
    }
  });
}

template <typename T>
void MaxPool2dT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c,
                             TensorT<T>* dx) const {
  const Shape s = c.x_shape;
  const int64_t plane_in = int64_t(s[2]) * s[3], plane_out = dy.size() / (int64_t(s[0]) * s[1]);
  TT_CHECK(dy.size() == int64_t(c.argmax.size()), "max pool backward: dy ", dy.shape());
  dx->resize_zero(s);
  ctx.pool->parallel_for(int64_t(s[0]) * s[1], [&](int64_t b, int64_t e, int) {
    for (int64_t nc = b; nc < e; ++nc)
      for (int64_t o = 0; o < plane_out; ++o)
        (*dx)[nc * plane_in + c.argmax[nc * plane_out + o]] += dy[nc * plane_out + o];
  });
}

template struct MaxPool2dT<float>;
template struct MaxPool2dT<double>;

}  // namespace transteleop
