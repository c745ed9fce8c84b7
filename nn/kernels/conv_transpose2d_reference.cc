#include "nn/kernels/conv_transpose2d_reference.h"

#include <cstdint>

namespace transteleop {

template <typename T>
void conv_transpose2d_reference_forward(const ConvParamsT<T>& L, const TensorT<T>& x, TensorT<T>* y) {
  const Shape xs = x.shape(), ys = y->shape();
  const int k = L.kernel;
  for (int n = 0; n < ys[0]; ++n)
    for (int o = 0; o < ys[1]; ++o) {
      T* yo = y->data() + (int64_t(n) * ys[1] + o) * ys[2] * ys[3];
      for (int64_t q = 0; q < int64_t(ys[2]) * ys[3]; ++q) yo[q] = L.has_bias ? L.b[o] : T(0);
    }
  for (int n = 0; n < xs[0]; ++n)
    for (int c = 0; c < xs[1]; ++c)
      for (int ih = 0; ih < xs[2]; ++ih)
        for (int iw = 0; iw < xs[3]; ++iw) {
          const T v = x[((int64_t(n) * xs[1] + c) * xs[2] + ih) * xs[3] + iw];
          for (int o = 0; o < ys[1]; ++o)
            for_each_tap(L, ih, iw, ys[2], ys[3], [&](int i, int j, int h, int w) {
              (*y)[((int64_t(n) * ys[1] + o) * ys[2] + h) * ys[3] + w] +=
                  v * L.W[((int64_t(c) * ys[1] + o) * k + i) * k + j];
            });
        }
}

template <typename T>
void conv_transpose2d_reference_backward(const ConvParamsT<T>& L, const TensorT<T>& x, const TensorT<T>& dy,
                                         ConvGradsT<T> G, TensorT<T>* dx) {
  const Shape xs = x.shape(), ys = dy.shape();
  const int k = L.kernel;
  if (dx) dx->resize_zero(xs);
  if (L.has_bias)
    for (int n = 0; n < ys[0]; ++n)
      for (int o = 0; o < ys[1]; ++o)
        for (int64_t q = 0; q < int64_t(ys[2]) * ys[3]; ++q)
          G.db[o] += dy[(int64_t(n) * ys[1] + o) * ys[2] * ys[3] + q];
  for (int n = 0; n < xs[0]; ++n)
    for (int c = 0; c < xs[1]; ++c)
      for (int ih = 0; ih < xs[2]; ++ih)
        for (int iw = 0; iw < xs[3]; ++iw) {
          const int64_t xi = ((int64_t(n) * xs[1] + c) * xs[2] + ih) * xs[3] + iw;
          T gx = 0;
          for (int o = 0; o < ys[1]; ++o)
            for_each_tap(L, ih, iw, ys[2], ys[3], [&](int i, int j, int h, int w) {
              const T g = dy[((int64_t(n) * ys[1] + o) * ys[2] + h) * ys[3] + w];
              const int64_t wi = ((int64_t(c) * ys[1] + o) * k + i) * k + j;
              gx += g * L.W[wi];
              G.dW[wi] += g * x[xi];
            });
          if (dx) (*dx)[xi] = gx;
        }
}

template void conv_transpose2d_reference_forward<float>(const ConvParams&, const Tensor&, Tensor*);
template void conv_transpose2d_reference_forward<double>(const ConvParamsT<double>&, const TensorT<double>&,
                                                         TensorT<double>*);
template void conv_transpose2d_reference_backward<float>(const ConvParams&, const Tensor&, const Tensor&,
                                                         ConvGrads, Tensor*);
template void conv_transpose2d_reference_backward<double>(const ConvParamsT<double>&, const TensorT<double>&,
                                                          const TensorT<double>&, ConvGradsT<double>,
                                                          TensorT<double>*);

}  // namespace transteleop
