#include "train/kernels/winograd23.h"

#include <algorithm>
#include <vector>

#include "train/kernels/gemm.h"

namespace transteleop {

namespace {

// The 1-D maps of F(2, 3) (applied to the columns, then to the rows, of a tile) and their
// adjoints. B^T: 4 -> 4 (input), G: 3 -> 4 (weights), A^T: 4 -> 2 (output).
inline void bt(const float* r, int s, float* o, int os) {
  o[0] = r[0] - r[2 * s], o[os] = r[s] + r[2 * s], o[2 * os] = r[2 * s] - r[s], o[3 * os] = r[s] - r[3 * s];
}
inline void b(const float* q, int s, float* o, int os) {  // adjoint of bt
  o[0] = q[0], o[os] = q[s] - q[2 * s] + q[3 * s], o[2 * os] = q[s] + q[2 * s] - q[0], o[3 * os] = -q[3 * s];
}
inline void gm(const float* r, int s, float* o, int os) {
  o[0] = r[0], o[os] = 0.5f * (r[0] + r[s] + r[2 * s]), o[2 * os] = 0.5f * (r[0] - r[s] + r[2 * s]),
  o[3 * os] = r[2 * s];
}
inline void gt(const float* q, int s, float* o, int os) {  // adjoint of gm
  o[0] = q[0] + 0.5f * (q[s] + q[2 * s]), o[os] = 0.5f * (q[s] - q[2 * s]),
  o[2 * os] = 0.5f * (q[s] + q[2 * s]) + q[3 * s];
}
inline void at(const float* r, int s, float* o, int os) {
  o[0] = r[0] + r[s] + r[2 * s], o[os] = r[s] - r[2 * s] - r[3 * s];
}
inline void a(const float* q, int s, float* o, int os) {  // adjoint of at
  o[0] = q[0], o[os] = q[0] + q[s], o[2 * os] = q[0] - q[s], o[3 * os] = -q[s];
}

// out (P x P) = F in F^T for a 1-D map F: Q -> P, in (Q x Q), both row-major.
template <int Q, int P, void (*F)(const float*, int, float*, int)>
inline void transform2d(const float* in, float* out) {
  float tmp[P * Q];  // F applied to each column: (P x Q)
  for (int j = 0; j < Q; ++j) F(in + j, Q, tmp + j, Q);
  for (int i = 0; i < P; ++i) F(tmp + i * Q, 1, out + i * P, 1);
}

struct Buffers {
  std::vector<float> v, m;  // V or dV (16, C, T); M or dM (16, O, T)
};
Buffers& buffers() {
  static thread_local Buffers b;
  return b;
}

// V[xi][c][t] = (B^T d B)[xi] for every input tile d (zero outside the image).
void input_transform(const Winograd23Geometry& g, int n, const float* x, float* V) {
  const int C = g.channels, H = g.height, W = g.width, th = g.tiles_h(), tw = g.tiles_w();
  const int64_t T = int64_t(n) * th * tw, xi_stride = int64_t(C) * T;
  for (int img = 0; img < n; ++img)
    for (int c = 0; c < C; ++c) {
      const float* xc = x + (int64_t(img) * C + c) * H * W;
      for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
          float d[16], v[16];
          const int y0 = 2 * ty - g.pad, x0 = 2 * tx - g.pad;
          for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
              const int yy = y0 + i, xx = x0 + j;
              d[i * 4 + j] = yy >= 0 && yy < H && xx >= 0 && xx < W ? xc[yy * W + xx] : 0.f;
            }
          transform2d<4, 4, bt>(d, v);
          const int64_t t = (int64_t(img) * th + ty) * tw + tx;
          float* out = V + int64_t(c) * T + t;
          for (int xi = 0; xi < 16; ++xi) out[xi * xi_stride] = v[xi];
        }
    }
}

// dx (overwritten) = the adjoint of input_transform applied to dV.
void input_adjoint(const Winograd23Geometry& g, int n, const float* dV, float* dx) {
  const int C = g.channels, H = g.height, W = g.width, th = g.tiles_h(), tw = g.tiles_w();
  const int64_t T = int64_t(n) * th * tw, xi_stride = int64_t(C) * T;
  std::fill(dx, dx + int64_t(n) * C * H * W, 0.f);
  for (int img = 0; img < n; ++img)
    for (int c = 0; c < C; ++c) {
      float* dxc = dx + (int64_t(img) * C + c) * H * W;
      for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
          const int64_t t = (int64_t(img) * th + ty) * tw + tx;
          const float* in = dV + int64_t(c) * T + t;
          float v[16], d[16];
          for (int xi = 0; xi < 16; ++xi) v[xi] = in[xi * xi_stride];
          transform2d<4, 4, b>(v, d);
          const int y0 = 2 * ty - g.pad, x0 = 2 * tx - g.pad;
          for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
              const int yy = y0 + i, xx = x0 + j;
              if (yy >= 0 && yy < H && xx >= 0 && xx < W) dxc[yy * W + xx] += d[i * 4 + j];
            }
        }
    }
}

// y[img][o] tiles = A^T M A (rows/columns past the output dropped).
void output_transform(const Winograd23Geometry& g, int n, const float* M, float* y) {
  const int O = g.out_channels, OH = g.out_height(), OW = g.out_width(), th = g.tiles_h(), tw = g.tiles_w();
  const int64_t T = int64_t(n) * th * tw, xi_stride = int64_t(O) * T;
  for (int img = 0; img < n; ++img)
    for (int o = 0; o < O; ++o) {
      float* yo = y + (int64_t(img) * O + o) * OH * OW;
      for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
          const int64_t t = (int64_t(img) * th + ty) * tw + tx;
          const float* in = M + int64_t(o) * T + t;
          float m[16], r[4];
          for (int xi = 0; xi < 16; ++xi) m[xi] = in[xi * xi_stride];
          transform2d<4, 2, at>(m, r);
          for (int i = 0; i < 2 && 2 * ty + i < OH; ++i)
            for (int j = 0; j < 2 && 2 * tx + j < OW; ++j) yo[(2 * ty + i) * OW + 2 * tx + j] = r[i * 2 + j];
        }
    }
}

// dM[xi][o][t] = (A dY A^T)[xi], dY the tile's output gradient (zero past the output).
void output_adjoint(const Winograd23Geometry& g, int n, const float* dy, float* dM) {
  const int O = g.out_channels, OH = g.out_height(), OW = g.out_width(), th = g.tiles_h(), tw = g.tiles_w();
  const int64_t T = int64_t(n) * th * tw, xi_stride = int64_t(O) * T;
  for (int img = 0; img < n; ++img)
    for (int o = 0; o < O; ++o) {
      const float* dyo = dy + (int64_t(img) * O + o) * OH * OW;
      for (int ty = 0; ty < th; ++ty)
        for (int tx = 0; tx < tw; ++tx) {
          float r[4], m[16];
          for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j) {
              const int yy = 2 * ty + i, xx = 2 * tx + j;
              r[i * 2 + j] = yy < OH && xx < OW ? dyo[yy * OW + xx] : 0.f;
            }
          transform2d<2, 4, a>(r, m);
          const int64_t t = (int64_t(img) * th + ty) * tw + tx;
          float* out = dM + int64_t(o) * T + t;
          for (int xi = 0; xi < 16; ++xi) out[xi * xi_stride] = m[xi];
        }
    }
}

}  // namespace

void winograd23_transform_weights(const Winograd23Geometry& g, const float* W, float* U, int o0, int o1) {
  // In 16 x 16 blocks of (o, c), so that both U (c fastest) and U^T (o fastest) are written in
  // 64-byte runs.
  constexpr int kB = 16;
  const int C = g.channels, O = g.out_channels;
  const int64_t xi_stride = int64_t(O) * C;
  float* UT = U + g.weights_size();
  float block[16][kB][kB];  // [xi][o][c]
  for (int ob = o0; ob < o1; ob += kB) {
    const int no = std::min(kB, o1 - ob);
    for (int cb = 0; cb < C; cb += kB) {
      const int nc = std::min(kB, C - cb);
      for (int o = 0; o < no; ++o)
        for (int c = 0; c < nc; ++c) {
          float u[16];
          transform2d<3, 4, gm>(W + (int64_t(ob + o) * C + cb + c) * 9, u);
          for (int xi = 0; xi < 16; ++xi) block[xi][o][c] = u[xi];
        }
      for (int xi = 0; xi < 16; ++xi) {
        for (int o = 0; o < no; ++o)
          std::copy(block[xi][o], block[xi][o] + nc, U + xi * xi_stride + int64_t(ob + o) * C + cb);
        for (int c = 0; c < nc; ++c)
          for (int o = 0; o < no; ++o) UT[xi * xi_stride + int64_t(cb + c) * O + ob + o] = block[xi][o][c];
      }
    }
  }
}

void winograd23_weight_grad(const Winograd23Geometry& g, const float* const* parts, int num_parts, float* dW,
                            int o0, int o1) {
  const int C = g.channels;
  const int64_t xi_stride = int64_t(g.out_channels) * C;
  for (int o = o0; o < o1; ++o)
    for (int c = 0; c < C; ++c) {
      float u[16] = {}, w[9];
      for (int k = 0; k < num_parts; ++k)
        for (int xi = 0; xi < 16; ++xi) u[xi] += parts[k][xi * xi_stride + int64_t(o) * C + c];
      transform2d<4, 3, gt>(u, w);
      float* out = dW + (int64_t(o) * C + c) * 9;
      for (int k = 0; k < 9; ++k) out[k] += w[k];
    }
}

void winograd23_forward(const Winograd23Geometry& g, int n, const float* x, const float* U, float* y) {
  const int C = g.channels, O = g.out_channels;
  const int64_t T = int64_t(n) * g.tiles_h() * g.tiles_w();
  Buffers& buf = buffers();
  if (int64_t(buf.v.size()) < 16 * C * T) buf.v.resize(16 * C * T);
  if (int64_t(buf.m.size()) < 16 * O * T) buf.m.resize(16 * O * T);
  input_transform(g, n, x, buf.v.data());
  for (int xi = 0; xi < 16; ++xi) {
    GemmArgs p;  // M_xi (O, T) = U_xi (O, C) V_xi (C, T)
    p.m = O, p.n = T, p.k = C, p.lda = C, p.ldb = T, p.ldc = T;
    gemm_fast(p, U + int64_t(xi) * O * C, buf.v.data() + xi * C * T, buf.m.data() + xi * O * T);
  }
  output_transform(g, n, buf.m.data(), y);
}

void winograd23_backward(const Winograd23Geometry& g, int n, const float* x, const float* dy, const float* U,
                         float* dU, float* dx) {
  const int C = g.channels, O = g.out_channels;
  const int64_t T = int64_t(n) * g.tiles_h() * g.tiles_w();
  Buffers& buf = buffers();
  if (int64_t(buf.v.size()) < 16 * C * T) buf.v.resize(16 * C * T);
  if (int64_t(buf.m.size()) < 16 * O * T) buf.m.resize(16 * O * T);
  input_transform(g, n, x, buf.v.data());  // recomputed rather than kept from the forward
  output_adjoint(g, n, dy, buf.m.data());
  for (int xi = 0; xi < 16; ++xi) {
    GemmArgs p;  // dU_xi (O, C) = dM_xi (O, T) V_xi^T
    p.trans_b = true, p.m = O, p.n = C, p.k = T, p.lda = T, p.ldb = T, p.ldc = C;
    gemm_fast(p, buf.m.data() + xi * O * T, buf.v.data() + xi * C * T, dU + int64_t(xi) * O * C);
  }
  if (!dx) return;
  for (int xi = 0; xi < 16; ++xi) {
    GemmArgs p;  // dV_xi (C, T) = U_xi^T dM_xi, into the V buffer
    p.m = C, p.n = T, p.k = O, p.lda = O, p.ldb = T, p.ldc = T;
    gemm_fast(p, U + g.weights_size() + int64_t(xi) * O * C, buf.m.data() + xi * O * T, buf.v.data() + xi * C * T);
  }
  input_adjoint(g, n, buf.v.data(), dx);
}

}  // namespace transteleop
