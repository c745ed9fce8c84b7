// The transforms run channels-last, vectorised across channels: each chunk's x (and dy) is
// transposed to (n, H, W, C) first, the transformed tiles are (16, T, C) row-major, and the
// outputs are transposed back to NCHW at the end (a few % of the pass; the per-tile scalar
// transforms of NCHW planes had cost as much as the products).
#include "train/kernels/winograd23.h"

#include <algorithm>
#include <vector>

#include "train/kernels/gemm.h"

namespace transteleop {

namespace {

// L channels at a time (8 = one AVX2 vector; 1 for the tail).
template <int L>
using Lanes = float[L];

// The 1-D maps of F(2, 3), applied to rows r[0], r[s], ... of L lanes each, and their adjoints.
// B^T: 4 -> 4 (input), G: 3 -> 4 (weights), A^T: 4 -> 2 (output).
template <int L>
inline void bt(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
  for (int j = 0; j < L; ++j) {
    const float r0 = r[0][j], r1 = r[s][j], r2 = r[2 * s][j], r3 = r[3 * s][j];
    o[0][j] = r0 - r2, o[os][j] = r1 + r2, o[2 * os][j] = r2 - r1, o[3 * os][j] = r1 - r3;
  }
}
template <int L>
inline void b(const Lanes<L>* q, int s, Lanes<L>* o, int os) {  // adjoint of bt
  for (int j = 0; j < L; ++j) {
    const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j], q3 = q[3 * s][j];
    o[0][j] = q0, o[os][j] = q1 - q2 + q3, o[2 * os][j] = q1 + q2 - q0, o[3 * os][j] = -q3;
  }
}
template <int L>
inline void gm(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
  for (int j = 0; j < L; ++j) {
    const float r0 = r[0][j], r1 = r[s][j], r2 = r[2 * s][j];
    o[0][j] = r0, o[os][j] = 0.5f * (r0 + r1 + r2), o[2 * os][j] = 0.5f * (r0 - r1 + r2), o[3 * os][j] = r2;
  }
}
template <int L>
inline void gt(const Lanes<L>* q, int s, Lanes<L>* o, int os) {  // adjoint of gm
  for (int j = 0; j < L; ++j) {
    const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j], q3 = q[3 * s][j];
    o[0][j] = q0 + 0.5f * (q1 + q2), o[os][j] = 0.5f * (q1 - q2), o[2 * os][j] = 0.5f * (q1 + q2) + q3;
  }
}
template <int L>
inline void at(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
  for (int j = 0; j < L; ++j) {
    const float r1 = r[s][j], r2 = r[2 * s][j];
    o[0][j] = r[0][j] + r1 + r2, o[os][j] = r1 - r2 - r[3 * s][j];
  }
}
template <int L>
inline void a(const Lanes<L>* q, int s, Lanes<L>* o, int os) {  // adjoint of at
  for (int j = 0; j < L; ++j) {
    const float q0 = q[0][j], q1 = q[s][j];
    o[0][j] = q0, o[os][j] = q0 + q1, o[2 * os][j] = q0 - q1, o[3 * os][j] = -q1;
  }
}

// out (P x P) = F in F^T for a 1-D map F: Q -> P; in (Q x Q), row-major, L lanes per entry.
template <int Q, int P, int L, void (*F)(const Lanes<L>*, int, Lanes<L>*, int)>
inline void transform2d(const Lanes<L>* in, Lanes<L>* out) {
  Lanes<L> tmp[P * Q];  // F applied to each column: (P x Q)
  for (int j = 0; j < Q; ++j) F(in + j, Q, tmp + j, Q);
  for (int i = 0; i < P; ++i) F(tmp + i * Q, 1, out + i * P, 1);
}

// The 2-D map of F applied channel by channel: in[k][c] (Q x Q rows) -> out[k][c] (P x P rows),
// written or added, for channels [0, n); 8 channels at a time, then the tail one by one.
template <int Q, int P, void (*F8)(const Lanes<8>*, int, Lanes<8>*, int),
          void (*F1)(const Lanes<1>*, int, Lanes<1>*, int), bool kAccumulate>
inline void map_rows(const float* const* in, float* const* out, int64_t n) {
  int64_t c = 0;
  for (; c + 8 <= n; c += 8) {
    Lanes<8> x[Q * Q], y[P * P];
    for (int k = 0; k < Q * Q; ++k)
      for (int j = 0; j < 8; ++j) x[k][j] = in[k][c + j];
    transform2d<Q, P, 8, F8>(x, y);
    for (int k = 0; k < P * P; ++k)
      for (int j = 0; j < 8; ++j) {
        if (kAccumulate)
          out[k][c + j] += y[k][j];
        else
          out[k][c + j] = y[k][j];
      }
  }
  for (; c < n; ++c) {
    Lanes<1> x[Q * Q], y[P * P];
    for (int k = 0; k < Q * Q; ++k) x[k][0] = in[k][c];
    transform2d<Q, P, 1, F1>(x, y);
    for (int k = 0; k < P * P; ++k) {
      if (kAccumulate)
        out[k][c] += y[k][0];
      else
        out[k][c] = y[k][0];
    }
  }
}

// b (cols, rows) with row stride ldb = a (rows, cols) with row stride lda, transposed; 8 x 8 blocks.
void transpose(const float* a, int64_t rows, int64_t cols, int64_t lda, float* b, int64_t ldb) {
  constexpr int kB = 8;
  for (int64_t r0 = 0; r0 < rows; r0 += kB)
    for (int64_t c0 = 0; c0 < cols; c0 += kB) {
      const int64_t r1 = std::min(rows, r0 + kB), c1 = std::min(cols, c0 + kB);
      for (int64_t c = c0; c < c1; ++c)
        for (int64_t r = r0; r < r1; ++r) b[c * ldb + r] = a[r * lda + c];
    }
}

struct Buffers {
  std::vector<float> xt;    // x (or dx) channels-last, (n, H, W, C)
  std::vector<float> v;     // V or dV (16, T, C)
  std::vector<float> m;     // M or dM (16, T, O)
  std::vector<float> mt;    // dM transposed (16, O, T)
  std::vector<float> yt;    // y or dy channels-last, (n, OH, OW, O)
  std::vector<float> zero;  // a row of zeros (padding), and a row that absorbs dropped outputs
  std::vector<float> sink;
};
Buffers& buffers() {
  static thread_local Buffers b;
  return b;
}
float* grown(std::vector<float>* v, int64_t n) {
  if (int64_t(v->size()) < n) v->resize(n);
  return v->data();
}

struct Chunk {
  int64_t T, hw, ohw;
};
Chunk chunk_of(const Winograd23Geometry& g, int n) {
  return {int64_t(n) * g.tiles_h() * g.tiles_w(), int64_t(g.height) * g.width,
          int64_t(g.out_height()) * g.out_width()};
}

// xt = x channels-last (n images of (C, hw) -> (hw, C)).
void to_channels_last(const float* x, int n, int C, int64_t hw, float* xt) {
  for (int img = 0; img < n; ++img) transpose(x + img * C * hw, C, hw, hw, xt + img * C * hw, C);
}
void from_channels_last(const float* xt, int n, int C, int64_t hw, float* x) {
  for (int img = 0; img < n; ++img) transpose(xt + img * C * hw, hw, C, C, x + img * C * hw, hw);
}

// f(img, ty, tx, t) for every tile of the chunk, t = its index in the transformed arrays.
template <typename F>
void for_each_tile(const Winograd23Geometry& g, int n, F&& f) {
  const int th = g.tiles_h(), tw = g.tiles_w();
  for (int img = 0; img < n; ++img)
    for (int ty = 0; ty < th; ++ty)
      for (int tx = 0; tx < tw; ++tx) f(img, ty, tx, (int64_t(img) * th + ty) * tw + tx);
}

// rows[16]: the channels-last rows of a tile's 4x4 input patch in xt (width C), `outside` for
// the positions in the zero padding.
template <typename P>
void patch_rows(const Winograd23Geometry& g, P* xt, P* outside, int img, int ty, int tx, P** rows) {
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const int yy = 2 * ty - g.pad + i, xx = 2 * tx - g.pad + j;
      rows[i * 4 + j] = yy < 0 || yy >= g.height || xx < 0 || xx >= g.width
                            ? outside
                            : xt + ((int64_t(img) * g.height + yy) * g.width + xx) * g.channels;
    }
}

// rows[4]: the channels-last rows of a tile's 2x2 outputs in yt (width O), `outside` for the
// positions past the map.
template <typename P>
void output_rows(const Winograd23Geometry& g, P* yt, P* outside, int img, int ty, int tx, P** rows) {
  const int OH = g.out_height(), OW = g.out_width();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const int yy = 2 * ty + i, xx = 2 * tx + j;
      rows[i * 2 + j] = yy < OH && xx < OW ? yt + ((int64_t(img) * OH + yy) * OW + xx) * g.out_channels : outside;
    }
}

// rows[16]: tile t's rows in a transformed array (16, T, width).
template <typename P>
void coordinate_rows(P* base, int64_t T, int64_t t, int width, P** rows) {
  for (int xi = 0; xi < 16; ++xi) rows[xi] = base + (xi * T + t) * width;
}

// V[xi][t][c] = (B^T d B)[xi] for every input tile d (zero outside the image).
void input_transform(const Winograd23Geometry& g, int n, const float* xt, const float* zero, float* V) {
  const int64_t T = chunk_of(g, n).T;
  for_each_tile(g, n, [&](int img, int ty, int tx, int64_t t) {
    const float* in[16];
    float* out[16];
    patch_rows(g, xt, zero, img, ty, tx, in);
    coordinate_rows(V, T, t, g.channels, out);
    map_rows<4, 4, bt<8>, bt<1>, false>(in, out, g.channels);
  });
}

// dxt (zeroed first) += the adjoint of input_transform applied to dV (the padding's share goes
// to the sink).
void input_adjoint(const Winograd23Geometry& g, int n, const float* dV, float* dxt, float* sink) {
  const int64_t T = chunk_of(g, n).T;
  std::fill(dxt, dxt + int64_t(n) * g.height * g.width * g.channels, 0.f);
  for_each_tile(g, n, [&](int img, int ty, int tx, int64_t t) {
    const float* in[16];
    float* out[16];
    coordinate_rows(dV, T, t, g.channels, in);
    patch_rows(g, dxt, sink, img, ty, tx, out);
    map_rows<4, 4, b<8>, b<1>, true>(in, out, g.channels);
  });
}

// yt[img][2ty + i][2tx + j] = (A^T M A)[i][j] per tile (outputs past the map go to the sink).
void output_transform(const Winograd23Geometry& g, int n, const float* M, float* yt, float* sink) {
  const int64_t T = chunk_of(g, n).T;
  for_each_tile(g, n, [&](int img, int ty, int tx, int64_t t) {
    const float* in[16];
    float* out[4];
    coordinate_rows(M, T, t, g.out_channels, in);
    output_rows(g, yt, sink, img, ty, tx, out);
    map_rows<4, 2, at<8>, at<1>, false>(in, out, g.out_channels);
  });
}

// dM[xi][t][o] = (A dY A^T)[xi], dY the tile's output gradient (zero past the map).
void output_adjoint(const Winograd23Geometry& g, int n, const float* dyt, const float* zero, float* dM) {
  const int64_t T = chunk_of(g, n).T;
  for_each_tile(g, n, [&](int img, int ty, int tx, int64_t t) {
    const float* in[4];
    float* out[16];
    output_rows(g, dyt, zero, img, ty, tx, in);
    coordinate_rows(dM, T, t, g.out_channels, out);
    map_rows<2, 4, a<8>, a<1>, false>(in, out, g.out_channels);
  });
}

}  // namespace

void winograd23_transform_weights(const Winograd23Geometry& g, const float* W, float* U, int o0, int o1) {
  const int C = g.channels, O = g.out_channels;
  const int64_t xi_stride = int64_t(O) * C;
  Buffers& buf = buffers();
  float* wt = grown(&buf.xt, 9 * int64_t(C));  // one output channel's W, (9, C)
  for (int o = o0; o < o1; ++o) {
    transpose(W + int64_t(o) * C * 9, C, 9, 9, wt, C);
    const float* in[9];
    float* out[16];
    for (int k = 0; k < 9; ++k) in[k] = wt + k * C;
    for (int xi = 0; xi < 16; ++xi) out[xi] = U + xi * xi_stride + int64_t(o) * C;
    map_rows<3, 4, gm<8>, gm<1>, false>(in, out, C);
  }
}

void winograd23_weight_grad(const Winograd23Geometry& g, const float* const* parts, int num_parts, float* dW,
                            int o0, int o1) {
  const int C = g.channels;
  const int64_t xi_stride = int64_t(g.out_channels) * C;
  Buffers& buf = buffers();
  float* sum = grown(&buf.v, 16 * int64_t(C));  // one output channel's dU, (16, C)
  float* wt = grown(&buf.m, 9 * int64_t(C));    // its dW, (9, C)
  for (int o = o0; o < o1; ++o) {
    for (int xi = 0; xi < 16; ++xi) {
      float* s = sum + xi * C;
      std::fill(s, s + C, 0.f);
      for (int k = 0; k < num_parts; ++k) {
        const float* p = parts[k] + xi * xi_stride + int64_t(o) * C;
        for (int c = 0; c < C; ++c) s[c] += p[c];
      }
    }
    const float* in[16];
    float* out[9];
    for (int xi = 0; xi < 16; ++xi) in[xi] = sum + xi * C;
    for (int k = 0; k < 9; ++k) out[k] = wt + k * C;
    map_rows<4, 3, gt<8>, gt<1>, false>(in, out, C);
    float* dw = dW + int64_t(o) * C * 9;
    for (int c = 0; c < C; ++c)
      for (int k = 0; k < 9; ++k) dw[c * 9 + k] += wt[k * C + c];
  }
}

void winograd23_forward(const Winograd23Geometry& g, int n, const float* x, const float* U, float* y) {
  const int C = g.channels, O = g.out_channels;
  const Chunk ch = chunk_of(g, n);
  Buffers& buf = buffers();
  float* xt = grown(&buf.xt, n * ch.hw * C);
  float* V = grown(&buf.v, 16 * ch.T * C);
  float* M = grown(&buf.m, 16 * ch.T * O);
  float* yt = grown(&buf.yt, n * ch.ohw * O);
  const float* zero = grown(&buf.zero, C);  // (only ever zero: grown() value-initialises)
  float* sink = grown(&buf.sink, std::max(C, O));
  to_channels_last(x, n, C, ch.hw, xt);
  input_transform(g, n, xt, zero, V);
  for (int xi = 0; xi < 16; ++xi) {
    GemmArgs p;  // M_xi (T, O) = V_xi (T, C) U_xi^T (C, O)
    p.trans_b = true, p.m = ch.T, p.n = O, p.k = C, p.lda = C, p.ldb = C, p.ldc = O;
    gemm_fast(p, V + xi * ch.T * C, U + int64_t(xi) * O * C, M + xi * ch.T * O);
  }
  output_transform(g, n, M, yt, sink);
  from_channels_last(yt, n, O, ch.ohw, y);
}

void winograd23_backward(const Winograd23Geometry& g, int n, const float* x, const float* dy, const float* U,
                         float* dU, float* dx) {
  const int C = g.channels, O = g.out_channels;
  const Chunk ch = chunk_of(g, n);
  Buffers& buf = buffers();
  float* xt = grown(&buf.xt, n * ch.hw * C);
  float* V = grown(&buf.v, 16 * ch.T * C);
  float* dM = grown(&buf.m, 16 * ch.T * O);
  float* dMT = grown(&buf.mt, 16 * ch.T * O);
  float* dyt = grown(&buf.yt, n * ch.ohw * O);
  const float* zero = grown(&buf.zero, std::max(C, O));
  float* sink = grown(&buf.sink, std::max(C, O));
  to_channels_last(x, n, C, ch.hw, xt);
  input_transform(g, n, xt, zero, V);  // recomputed rather than kept from the forward
  to_channels_last(dy, n, O, ch.ohw, dyt);
  output_adjoint(g, n, dyt, zero, dM);
  for (int xi = 0; xi < 16; ++xi) {
    transpose(dM + xi * ch.T * O, ch.T, O, O, dMT + xi * ch.T * O, ch.T);
    GemmArgs p;  // dU_xi (O, C) = dM_xi^T (O, T) V_xi (T, C)
    p.m = O, p.n = C, p.k = ch.T, p.lda = ch.T, p.ldb = C, p.ldc = C;
    gemm_fast(p, dMT + xi * ch.T * O, V + xi * ch.T * C, dU + int64_t(xi) * O * C);
  }
  if (!dx) return;
  for (int xi = 0; xi < 16; ++xi) {
    GemmArgs p;  // dV_xi (T, C) = dM_xi (T, O) U_xi (O, C), into the V buffer
    p.m = ch.T, p.n = C, p.k = O, p.lda = O, p.ldb = C, p.ldc = C;
    gemm_fast(p, dM + xi * ch.T * O, U + int64_t(xi) * O * C, V + xi * ch.T * C);
  }
  input_adjoint(g, n, V, xt, sink);  // dx channels-last, in the xt buffer
  from_channels_last(xt, n, C, ch.hw, dx);
}

}  // namespace transteleop
