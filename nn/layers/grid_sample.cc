#include "nn/layers/grid_sample.h"

#include <array>
#include <cmath>

namespace transteleop {

namespace {
// The 4 neighbours of a sample point and their bilinear weights.
template <typename T>
struct Bilinear {
  int x0, y0;
  T wx1, wy1;  // weights of the x0+1 column and y0+1 row (the others get 1 - w)
  T ix_scale, iy_scale;  // d ix / d grid_x, d iy / d grid_y

  // The weights of the corners 00, 01, 10, 11 as (row, col).
  std::array<T, 4> weights() const {
    return {(1 - wx1) * (1 - wy1), wx1 * (1 - wy1), (1 - wx1) * wy1, wx1 * wy1};
  }
};

template <typename T>
Bilinear<T> bilinear(T gx, T gy, int H, int W) {
  const T ix = ((gx + T(1)) * T(W) - T(1)) / T(2);
  const T iy = ((gy + T(1)) * T(H) - T(1)) / T(2);
  const T fx = std::floor(ix), fy = std::floor(iy);
  return {int(fx), int(fy), ix - fx, iy - fy, T(W) / T(2), T(H) / T(2)};
}

inline bool inside(int y, int x, int H, int W) { return y >= 0 && y < H && x >= 0 && x < W; }
}  // namespace

template <typename T>
void GridSampleT<T>::forward(ExecContext& ctx, const TensorT<T>& image, const TensorT<T>& grid,
                             TensorT<T>* y, Cache* c) const {
  const Shape is = image.shape(), gs = grid.shape();
  TT_CHECK(is.rank == 4 && gs.rank == 4 && gs[0] == is[0] && gs[3] == 2, "grid sample: image ", is,
           " grid ", gs, " expected (N, C, H, W) and (N, OH, OW, 2)");
  const int N = is[0], C = is[1], H = is[2], W = is[3], OH = gs[1], OW = gs[2];
  y->resize({N, C, OH, OW});
  c->image = &image;
  c->grid = &grid;
  ctx.pool->parallel_for(N, [&](int64_t n0, int64_t n1, int) {
    for (int64_t n = n0; n < n1; ++n)
      for (int64_t p = 0; p < int64_t(OH) * OW; ++p) {
        const T* g = grid.data() + (n * OH * OW + p) * 2;
        const Bilinear<T> b = bilinear(g[0], g[1], H, W);
        const std::array<T, 4> w = b.weights();
        for (int ch = 0; ch < C; ++ch) {
          const T* img = image.data() + (n * C + ch) * H * W;
          T v = 0;
          for (int k = 0; k < 4; ++k) {
            const int yy = b.y0 + k / 2, xx = b.x0 + k % 2;
            if (inside(yy, xx, H, W)) v += w[k] * img[yy * W + xx];
          }
          (*y)[(n * C + ch) * OH * OW + p] = v;
        }
      }
  });
}

template <typename T>
void GridSampleT<T>::backward(ExecContext& ctx, const TensorT<T>& dy, const Cache& c,
                              TensorT<T>* dimage, TensorT<T>* dgrid) const {
  const TensorT<T>& image = *c.image;
  const TensorT<T>& grid = *c.grid;
  const Shape is = image.shape(), gs = grid.shape();
  const int N = is[0], C = is[1], H = is[2], W = is[3], OH = gs[1], OW = gs[2];
  TT_CHECK(dy.shape() == Shape({N, C, OH, OW}), "grid sample backward: dy ", dy.shape());
  if (dimage) dimage->resize_zero(is);
  dgrid->resize(gs);
  ctx.pool->parallel_for(N, [&](int64_t n0, int64_t n1, int) {
    for (int64_t n = n0; n < n1; ++n)
      for (int64_t p = 0; p < int64_t(OH) * OW; ++p) {
        const T* g = grid.data() + (n * OH * OW + p) * 2;
        const Bilinear<T> b = bilinear(g[0], g[1], H, W);
        const std::array<T, 4> w = b.weights();
        // d w / d ix and d w / d iy for the 4 corners (00, 01, 10, 11 as (row, col)).
        const T dwx[4] = {-(1 - b.wy1), (1 - b.wy1), -b.wy1, b.wy1};
        const T dwy[4] = {-(1 - b.wx1), -b.wx1, (1 - b.wx1), b.wx1};
        T dix = 0, diy = 0;
        for (int ch = 0; ch < C; ++ch) {
          const T gout = dy[(n * C + ch) * OH * OW + p];
          const T* img = image.data() + (n * C + ch) * H * W;
          for (int k = 0; k < 4; ++k) {
            const int yy = b.y0 + k / 2, xx = b.x0 + k % 2;
            if (!inside(yy, xx, H, W)) continue;
            const T v = img[yy * W + xx];
            dix += gout * v * dwx[k];
            diy += gout * v * dwy[k];
            if (dimage) (*dimage)[(n * C + ch) * H * W + yy * W + xx] += gout * w[k];
          }
        }
        T* dg = dgrid->data() + (n * OH * OW + p) * 2;
        dg[0] = dix * b.ix_scale;
        dg[1] = diy * b.iy_scale;
      }
  });
}

template struct GridSampleT<float>;
template struct GridSampleT<double>;

}  // namespace transteleop
