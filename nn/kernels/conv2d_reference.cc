#include "nn/kernels/conv2d_reference.h"

#include <cstdint>

namespace transteleop {

template <typename T>
void conv2d_reference_forward(const ConvParamsT<T>& L, const TensorT<T>& x, TensorT<T>* y) {
  const Shape xs = x.shape(), ys = y->shape();
  const int k = L.kernel;
  for (int n = 0; n < ys[0]; ++n)
    for (int o = 0; o < ys[1]; ++o)
      for (int oh = 0; oh < ys[2]; ++oh)
        for (int ow = 0; ow < ys[3]; ++ow) {
          T sum = L.has_bias ? L.b[o] : T(0);
          for (int c = 0; c < xs[1]; ++c)
            for_each_tap(L, oh, ow, xs[2], xs[3], [&](int i, int j, int h, int w) {
              sum += L.W[((int64_t(o) * xs[1] + c) * k + i) * k + j] *
                     x[((int64_t(n) * xs[1] + c) * xs[2] + h) * xs[3] + w];
            });
          (*y)[((int64_t(n) * ys[1] + o) * ys[2] + oh) * ys[3] + ow] = sum;
        }
}

template <typename T>
void conv2d_reference_backward(const ConvParamsT<T>& L, const TensorT<T>& x, const TensorT<T>& dy,
                               ConvGradsT<T> G, TensorT<T>* dx) {
  const Shape xs = x.shape(), ys = dy.shape();
  const int k = L.kernel;
  if (dx) dx->resize_zero(xs);
  for (int n = 0; n < ys[0]; ++n)
    for (int o = 0; o < ys[1]; ++o)
      for (int oh = 0; oh < ys[2]; ++oh)
        for (int ow = 0; ow < ys[3]; ++ow) {
          const T g = dy[((int64_t(n) * ys[1] + o) * ys[2] + oh) * ys[3] + ow];
          if (L.has_bias) G.db[o] += g;
          for (int c = 0; c < xs[1]; ++c)
            for_each_tap(L, oh, ow, xs[2], xs[3], [&](int i, int j, int h, int w) {
              const int64_t xi = ((int64_t(n) * xs[1] + c) * xs[2] + h) * xs[3] + w;
              const int64_t wi = ((int64_t(o) * xs[1] + c) * k + i) * k + j;
              G.dW[wi] += g * x[xi];
              if (dx) (*dx)[xi] += g * L.W[wi];
            });
        }
}

template void conv2d_reference_forward<float>(const ConvParams&, const Tensor&, Tensor*);
template void conv2d_reference_forward<double>(const ConvParamsT<double>&, const TensorT<double>&,
                                               TensorT<double>*);
template void conv2d_reference_backward<float>(const ConvParams&, const Tensor&, const Tensor&, ConvGrads,
                                               Tensor*);
template void conv2d_reference_backward<double>(const ConvParamsT<double>&, const TensorT<double>&,
                                                const TensorT<double>&, ConvGradsT<double>, TensorT<double>*);

}  // namespace transteleop
