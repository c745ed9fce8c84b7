#include "nn/layers/affine_grid.h"

namespace transteleop {

template <typename T>
void AffineGridT<T>::forward(ExecContext& ctx, const TensorT<T>& theta, TensorT<T>* grid) const {
  TT_CHECK(theta.rank() == 2 && theta.dim(1) == 6, "affine grid: theta ", theta.shape(),
           " expected (N, 6)");
  const int N = theta.dim(0);
  grid->resize({N, height, width, 2});
  for (int n = 0; n < N; ++n) {
    const T* t = theta.data() + n * 6;
    for (int i = 0; i < height; ++i) {
      const T v = T(2 * i + 1) / T(height) - T(1);
      for (int j = 0; j < width; ++j) {
        const T u = T(2 * j + 1) / T(width) - T(1);
        T* g = grid->data() + ((int64_t(n) * height + i) * width + j) * 2;
        g[0] = t[0] * u + t[1] * v + t[2];
        g[1] = t[3] * u + t[4] * v + t[5];
      }
    }
  }
}

template <typename T>
void AffineGridT<T>::backward(ExecContext& ctx, const TensorT<T>& dgrid, TensorT<T>* dtheta) const {
  const int N = dgrid.dim(0);
  TT_CHECK(dgrid.shape() == Shape({N, height, width, 2}), "affine grid backward: dgrid ",
           dgrid.shape());
  dtheta->resize_zero({N, 6});
  for (int n = 0; n < N; ++n) {
    double acc[6] = {0, 0, 0, 0, 0, 0};
    for (int i = 0; i < height; ++i) {
      const double v = double(2 * i + 1) / height - 1;
      for (int j = 0; j < width; ++j) {
        const double u = double(2 * j + 1) / width - 1;
        const T* g = dgrid.data() + ((int64_t(n) * height + i) * width + j) * 2;
        for (int r = 0; r < 2; ++r) {
          acc[3 * r + 0] += g[r] * u;
          acc[3 * r + 1] += g[r] * v;
          acc[3 * r + 2] += g[r];
        }
      }
    }
    for (int k = 0; k < 6; ++k) (*dtheta)[n * 6 + k] = T(acc[k]);
  }
}

template struct AffineGridT<float>;
template struct AffineGridT<double>;

}  // namespace transteleop
