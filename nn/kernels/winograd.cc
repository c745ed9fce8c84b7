// The transforms run channels-last, vectorised across channels: each thread's images of x (and
// dy) are transposed to (n, H, W, C) first, the transformed tiles are (P, T, C) row-major, and
// the outputs are transposed back to NCHW at the end (a few % of the pass; per-tile scalar
// transforms of NCHW planes had cost as much as the products).
#include "nn/kernels/winograd.h"

#include <algorithm>
#include <vector>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "core/error.h"
#include "nn/kernels/gemm.h"

namespace transteleop {

namespace {

// L channels at a time (8 = one AVX2 vector; 1 for the tail).
template <int L>
using Lanes = float[L];

// The 1-D maps of F(m, 3), applied to rows r[0], r[s], ... of L lanes each, and their adjoints:
// B^T: alpha -> alpha (input), G: 3 -> alpha (weights), A^T: alpha -> m (output); b, gt and a
// are the transposes (B, G^T, A).
template <int m>
struct Maps;

// F(2, 3): points 0, 1, -1, inf.
//   B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1]   G = [1 0 0; .5 .5 .5; .5 -.5 .5; 0 0 1]
//   A^T = [1 1 1 0; 0 1 -1 -1]
template <>
struct Maps<2> {
  template <int L>
  static void bt(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float r0 = r[0][j], r1 = r[s][j], r2 = r[2 * s][j], r3 = r[3 * s][j];
      o[0][j] = r0 - r2, o[os][j] = r1 + r2, o[2 * os][j] = r2 - r1, o[3 * os][j] = r1 - r3;
    }
  }
  template <int L>
  static void b(const Lanes<L>* q, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j], q3 = q[3 * s][j];
      o[0][j] = q0, o[os][j] = q1 - q2 + q3, o[2 * os][j] = q1 + q2 - q0, o[3 * os][j] = -q3;
    }
  }
  template <int L>
  static void gm(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float r0 = r[0][j], r1 = r[s][j], r2 = r[2 * s][j];
      o[0][j] = r0, o[os][j] = 0.5f * (r0 + r1 + r2), o[2 * os][j] = 0.5f * (r0 - r1 + r2), o[3 * os][j] = r2;
    }
  }
  template <int L>
  static void gt(const Lanes<L>* q, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j], q3 = q[3 * s][j];
      o[0][j] = q0 + 0.5f * (q1 + q2), o[os][j] = 0.5f * (q1 - q2), o[2 * os][j] = 0.5f * (q1 + q2) + q3;
    }
  }
  template <int L>
  static void at(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float r1 = r[s][j], r2 = r[2 * s][j];
      o[0][j] = r[0][j] + r1 + r2, o[os][j] = r1 - r2 - r[3 * s][j];
    }
  }
  template <int L>
  static void a(const Lanes<L>* q, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float q0 = q[0][j], q1 = q[s][j];
      o[0][j] = q0, o[os][j] = q0 + q1, o[2 * os][j] = q0 - q1, o[3 * os][j] = -q1;
    }
  }
};

// F(3, 3): points 0, 1, -1, 2, inf.
//   B^T = [2 -1 -2 1 0; 0 2 1 -1 0; 0 -2 3 -1 0; 0 -1 0 1 0; 0 2 -1 -2 1]
//   G = [1/2 0 0; 1/2 1/2 1/2; 1/6 -1/6 1/6; 1/6 1/3 2/3; 0 0 1]
//   A^T = [1 1 1 1 0; 0 1 -1 2 0; 0 1 1 4 1]
template <>
struct Maps<3> {
  template <int L>
  static void bt(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float r0 = r[0][j], r1 = r[s][j], r2 = r[2 * s][j], r3 = r[3 * s][j], r4 = r[4 * s][j];
      o[0][j] = 2.f * (r0 - r2) + (r3 - r1);
      o[os][j] = 2.f * r1 + (r2 - r3);
      o[2 * os][j] = 3.f * r2 - 2.f * r1 - r3;
      o[3 * os][j] = r3 - r1;
      o[4 * os][j] = 2.f * (r1 - r3) + (r4 - r2);
    }
  }
  template <int L>
  static void b(const Lanes<L>* q, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j], q3 = q[3 * s][j], q4 = q[4 * s][j];
      o[0][j] = 2.f * q0;
      o[os][j] = 2.f * (q1 - q2 + q4) - q0 - q3;
      o[2 * os][j] = q1 + 3.f * q2 - 2.f * q0 - q4;
      o[3 * os][j] = q0 - q1 - q2 + q3 - 2.f * q4;
      o[4 * os][j] = q4;
    }
  }
  template <int L>
  static void gm(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float r0 = r[0][j], r1 = r[s][j], r2 = r[2 * s][j];
      o[0][j] = 0.5f * r0;
      o[os][j] = 0.5f * (r0 + r1 + r2);
      o[2 * os][j] = (r0 - r1 + r2) / 6.f;
      o[3 * os][j] = (r0 + 2.f * r1 + 4.f * r2) / 6.f;
      o[4 * os][j] = r2;
    }
  }
  template <int L>
  static void gt(const Lanes<L>* q, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j], q3 = q[3 * s][j], q4 = q[4 * s][j];
      o[0][j] = 0.5f * (q0 + q1) + (q2 + q3) / 6.f;
      o[os][j] = 0.5f * q1 + (2.f * q3 - q2) / 6.f;
      o[2 * os][j] = 0.5f * q1 + (q2 + 4.f * q3) / 6.f + q4;
    }
  }
  template <int L>
  static void at(const Lanes<L>* r, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float r1 = r[s][j], r2 = r[2 * s][j], r3 = r[3 * s][j];
      o[0][j] = r[0][j] + r1 + r2 + r3;
      o[os][j] = r1 - r2 + 2.f * r3;
      o[2 * os][j] = r1 + r2 + 4.f * r3 + r[4 * s][j];
    }
  }
  template <int L>
  static void a(const Lanes<L>* q, int s, Lanes<L>* o, int os) {
    for (int j = 0; j < L; ++j) {
      const float q0 = q[0][j], q1 = q[s][j], q2 = q[2 * s][j];
      o[0][j] = q0, o[os][j] = q0 + q1 + q2, o[2 * os][j] = q0 - q1 + q2;
      o[3 * os][j] = q0 + 2.f * q1 + 4.f * q2, o[4 * os][j] = q2;
    }
  }
};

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

#if defined(__AVX2__)
// One full 8 x 8 block in registers (unpack, shuffle, then swap the 128-bit halves).
inline void transpose8x8(const float* a, int64_t lda, float* b, int64_t ldb) {
  __m256 r[8], t[8];
  for (int i = 0; i < 8; ++i) r[i] = _mm256_loadu_ps(a + i * lda);
  for (int i = 0; i < 8; i += 2) t[i] = _mm256_unpacklo_ps(r[i], r[i + 1]), t[i + 1] = _mm256_unpackhi_ps(r[i], r[i + 1]);
  for (int i = 0; i < 8; i += 4) {
    r[i] = _mm256_shuffle_ps(t[i], t[i + 2], _MM_SHUFFLE(1, 0, 1, 0));
    r[i + 1] = _mm256_shuffle_ps(t[i], t[i + 2], _MM_SHUFFLE(3, 2, 3, 2));
    r[i + 2] = _mm256_shuffle_ps(t[i + 1], t[i + 3], _MM_SHUFFLE(1, 0, 1, 0));
    r[i + 3] = _mm256_shuffle_ps(t[i + 1], t[i + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
  for (int i = 0; i < 4; ++i) {
    _mm256_storeu_ps(b + i * ldb, _mm256_permute2f128_ps(r[i], r[i + 4], 0x20));
    _mm256_storeu_ps(b + (i + 4) * ldb, _mm256_permute2f128_ps(r[i], r[i + 4], 0x31));
  }
}
#endif

// b (cols, rows) with row stride ldb = a (rows, cols) with row stride lda, transposed; 8 x 8
// blocks (in registers on AVX2), the edges one by one.
void transpose(const float* a, int64_t rows, int64_t cols, int64_t lda, float* b, int64_t ldb) {
  constexpr int kB = 8;
  for (int64_t r0 = 0; r0 < rows; r0 += kB)
    for (int64_t c0 = 0; c0 < cols; c0 += kB) {
      const int64_t r1 = std::min(rows, r0 + kB), c1 = std::min(cols, c0 + kB);
#if defined(__AVX2__)
      if (r1 - r0 == kB && c1 - c0 == kB) {
        transpose8x8(a + r0 * lda + c0, lda, b + c0 * ldb + r0, ldb);
        continue;
      }
#endif
      for (int64_t c = c0; c < c1; ++c)
        for (int64_t r = r0; r < r1; ++r) b[c * ldb + r] = a[r * lda + c];
    }
}

float* grown(std::vector<float>* v, int64_t n) {
  if (int64_t(v->size()) < n) v->resize(n);
  return v->data();
}

// x (n images of (C, hw)) <-> xt ((hw, C) each).
void to_channels_last(const float* x, int n, int C, int64_t hw, float* xt) {
  for (int img = 0; img < n; ++img) transpose(x + img * C * hw, C, hw, hw, xt + img * C * hw, C);
}
void from_channels_last(const float* xt, int n, int C, int64_t hw, float* x) {
  for (int img = 0; img < n; ++img) transpose(xt + img * C * hw, hw, C, C, x + img * C * hw, hw);
}

// f(local image, ty, tx, t) for every tile of images [n0, n1); t = the tile's row in the
// full-batch transformed arrays, the local image counts from n0.
template <typename F>
void for_each_tile(const WinogradGeometry& g, int n0, int n1, F&& f) {
  const int th = g.tiles_h(), tw = g.tiles_w();
  for (int img = n0; img < n1; ++img)
    for (int ty = 0; ty < th; ++ty)
      for (int tx = 0; tx < tw; ++tx) f(img - n0, ty, tx, (int64_t(img) * th + ty) * tw + tx);
}

// rows[alpha^2]: the channels-last rows of a tile's input patch in xt (width C), `outside` for
// the positions in the zero padding.
template <int m, typename P>
void patch_rows(const WinogradGeometry& g, P* xt, P* outside, int img, int ty, int tx, P** rows) {
  constexpr int kA = m + 2;
  for (int i = 0; i < kA; ++i)
    for (int j = 0; j < kA; ++j) {
      const int yy = m * ty - g.pad + i, xx = m * tx - g.pad + j;
      rows[i * kA + j] = yy < 0 || yy >= g.height || xx < 0 || xx >= g.width
                             ? outside
                             : xt + ((int64_t(img) * g.height + yy) * g.width + xx) * g.channels;
    }
}

// rows[m^2]: the channels-last rows of a tile's outputs in yt (width O), `outside` for the
// positions past the map.
template <int m, typename P>
void output_rows(const WinogradGeometry& g, P* yt, P* outside, int img, int ty, int tx, P** rows) {
  const int OH = g.out_height(), OW = g.out_width();
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      const int yy = m * ty + i, xx = m * tx + j;
      rows[i * m + j] = yy < OH && xx < OW ? yt + ((int64_t(img) * OH + yy) * OW + xx) * g.out_channels : outside;
    }
}

// rows[P]: tile t's rows in a transformed array (P, T, width), planes `plane` apart.
template <int kP, typename P>
void coordinate_rows(P* base, int64_t plane, int64_t t, int width, P** rows) {
  for (int xi = 0; xi < kP; ++xi) rows[xi] = base + xi * plane + t * width;
}

template <int m>
void input_transform(WinogradWorkspace& buf, const WinogradGeometry& g, int n, const float* x, float* V, int n0, int n1) {
  constexpr int kA = m + 2, kP = kA * kA;
  const int C = g.channels;
  const int64_t hw = int64_t(g.height) * g.width;
  float* xt = grown(&buf.xt, (n1 - n0) * hw * C);
  const float* zero = grown(&buf.zero, C);  // (only ever zero: grown() value-initialises)
  to_channels_last(x + n0 * C * hw, n1 - n0, C, hw, xt);
  for_each_tile(g, n0, n1, [&](int img, int ty, int tx, int64_t t) {
    const float* in[kP];
    float* out[kP];
    patch_rows<m>(g, static_cast<const float*>(xt), zero, img, ty, tx, in);
    coordinate_rows<kP>(V, g.v_plane(n), t, C, out);
    map_rows<kA, kA, Maps<m>::template bt<8>, Maps<m>::template bt<1>, false>(in, out, C);
  });
}

// The padding's share goes to the sink.
template <int m>
void input_adjoint(WinogradWorkspace& buf, const WinogradGeometry& g, int n, const float* dV, float* dx, int n0, int n1) {
  constexpr int kA = m + 2, kP = kA * kA;
  const int C = g.channels;
  const int64_t hw = int64_t(g.height) * g.width;
  float* dxt = grown(&buf.xt, (n1 - n0) * hw * C);
  float* sink = grown(&buf.sink, C);
  std::fill(dxt, dxt + (n1 - n0) * hw * C, 0.f);
  for_each_tile(g, n0, n1, [&](int img, int ty, int tx, int64_t t) {
    const float* in[kP];
    float* out[kP];
    coordinate_rows<kP>(dV, g.v_plane(n), t, C, in);
    patch_rows<m>(g, dxt, sink, img, ty, tx, out);
    map_rows<kA, kA, Maps<m>::template b<8>, Maps<m>::template b<1>, true>(in, out, C);
  });
  from_channels_last(dxt, n1 - n0, C, hw, dx + n0 * C * hw);
}

// Outputs past the map go to the sink.
template <int m>
void output_transform(WinogradWorkspace& buf, const WinogradGeometry& g, int n, const float* M, float* y, int n0, int n1) {
  constexpr int kA = m + 2, kP = kA * kA;
  const int O = g.out_channels;
  const int64_t ohw = int64_t(g.out_height()) * g.out_width();
  float* yt = grown(&buf.yt, (n1 - n0) * ohw * O);
  float* sink = grown(&buf.sink, O);
  for_each_tile(g, n0, n1, [&](int img, int ty, int tx, int64_t t) {
    const float* in[kP];
    float* out[m * m];
    coordinate_rows<kP>(M, g.m_plane(n), t, O, in);
    output_rows<m>(g, yt, sink, img, ty, tx, out);
    map_rows<kA, m, Maps<m>::template at<8>, Maps<m>::template at<1>, false>(in, out, O);
  });
  from_channels_last(yt, n1 - n0, O, ohw, y + n0 * O * ohw);
}

// dY is zero past the map.
template <int m>
void output_adjoint(WinogradWorkspace& buf, const WinogradGeometry& g, int n, const float* dy, float* dM, int n0, int n1) {
  constexpr int kA = m + 2, kP = kA * kA;
  const int O = g.out_channels;
  const int64_t ohw = int64_t(g.out_height()) * g.out_width();
  float* dyt = grown(&buf.yt, (n1 - n0) * ohw * O);
  const float* zero = grown(&buf.zero, O);
  to_channels_last(dy + n0 * O * ohw, n1 - n0, O, ohw, dyt);
  for_each_tile(g, n0, n1, [&](int img, int ty, int tx, int64_t t) {
    const float* in[m * m];
    float* out[kP];
    output_rows<m>(g, static_cast<const float*>(dyt), zero, img, ty, tx, in);
    coordinate_rows<kP>(dM, g.m_plane(n), t, O, out);
    map_rows<m, kA, Maps<m>::template a<8>, Maps<m>::template a<1>, false>(in, out, O);
  });
}

// W and dW are (O, C, 3, 3): 8 channels' 3x3 kernels are 72 consecutive floats, transposed to
// and from 9 rows of 8 lanes in registers (no transposed copy in memory).
template <int m, int L>
void transform_weights_lanes(const float* w, int64_t xi_stride, float* u) {  // w = W[o][c], u = U[0][o][c]
  constexpr int kA = m + 2, kP = kA * kA;
  Lanes<L> x[9], y[kP];
  for (int j = 0; j < L; ++j)
    for (int k = 0; k < 9; ++k) x[k][j] = w[j * 9 + k];
  transform2d<3, kA, L, Maps<m>::template gm<L>>(x, y);
  for (int xi = 0; xi < kP; ++xi)
    for (int j = 0; j < L; ++j) u[xi * xi_stride + j] = y[xi][j];
}

template <int m>
void transform_weights(const WinogradGeometry& g, const float* W, float* U, int o0, int o1) {
  const int C = g.channels;
#if defined(__AVX2__)
  constexpr int kP = (m + 2) * (m + 2), kBlock = 32;
  alignas(32) float stage[kP * kBlock];
#endif
  for (int o = o0; o < o1; ++o) {
    const float* w = W + int64_t(o) * C * 9;
    float* u = U + int64_t(o) * C;
    int c = 0;
#if defined(__AVX2__)
    // Blocks of 32 channels staged in L1, then each plane's 128 bytes streamed out in full lines
    // with non-temporal stores: the 25 (F(3x3, 3x3)) write streams of half lines, each store
    // fetching its line first, had stalled on the stores. (U is 26 MB per residual conv, more
    // than this CPU's L2 holds by far, so it is not read back from cache either way.) Needs U
    // 32-byte aligned (Tensor storage is 64) and planes a multiple of 8 floats apart.
    if ((reinterpret_cast<uintptr_t>(u) & 31) == 0 && (g.u_plane() & 7) == 0) {
      for (; c + kBlock <= C; c += kBlock) {
        for (int b = 0; b < kBlock; b += 8) transform_weights_lanes<m, 8>(w + (c + b) * 9, kBlock, stage + b);
        for (int xi = 0; xi < kP; ++xi)
          for (int b = 0; b < kBlock; b += 8)
            _mm256_stream_ps(u + xi * g.u_plane() + c + b, _mm256_load_ps(stage + xi * kBlock + b));
      }
    }
#endif
    for (; c + 8 <= C; c += 8) transform_weights_lanes<m, 8>(w + c * 9, g.u_plane(), u + c);
    for (; c < C; ++c) transform_weights_lanes<m, 1>(w + c * 9, g.u_plane(), u + c);
  }
#if defined(__AVX2__)
  _mm_sfence();
#endif
}

template <int m, int L>
void weight_grad_lanes(const float* du, int64_t xi_stride, float* dw) {  // du = dU[0][o][c], dw = dW[o][c]
  constexpr int kA = m + 2, kP = kA * kA;
  Lanes<L> x[kP], y[9];
  for (int xi = 0; xi < kP; ++xi)
    for (int j = 0; j < L; ++j) x[xi][j] = du[xi * xi_stride + j];
  transform2d<kA, 3, L, Maps<m>::template gt<L>>(x, y);
  for (int j = 0; j < L; ++j)
    for (int k = 0; k < 9; ++k) dw[j * 9 + k] += y[k][j];
}

template <int m>
void weight_grad(const WinogradGeometry& g, const float* dU, float* dW, int o0, int o1) {
  const int C = g.channels;
  for (int o = o0; o < o1; ++o) {
    const float* du = dU + int64_t(o) * C;
    float* dw = dW + int64_t(o) * C * 9;
    int c = 0;
    for (; c + 8 <= C; c += 8) weight_grad_lanes<m, 8>(du + c, g.u_plane(), dw + c * 9);
    for (; c < C; ++c) weight_grad_lanes<m, 1>(du + c, g.u_plane(), dw + c * 9);
  }
}

// Calls the F(m, 3) instance of f for g.m.
#define TT_WINOGRAD_DISPATCH(f, ...)                                                   \
  do {                                                                                 \
    TT_CHECK(g.m == 2 || g.m == 3, "Winograd tile size must be 2 or 3, got ", g.m);   \
    if (g.m == 2)                                                                      \
      f<2>(__VA_ARGS__);                                                               \
    else                                                                               \
      f<3>(__VA_ARGS__);                                                               \
  } while (0)

// Column blocks per coordinate: the fewest (up to 4, each at least 64 columns wide) that make
// the items divide evenly among the threads; 1 if none does.
int column_blocks(const WinogradGeometry& g, int threads) {
  const int cols = std::min(g.channels, g.out_channels);
  for (int s = 1; s <= 4 && cols / s >= 64; ++s)
    if (g.points() * s % threads == 0) return s;
  return 1;
}

}  // namespace

int winograd_tile_for(int out_h, int out_w) {
  auto products = [&](int m) { return int64_t((out_h + m - 1) / m) * ((out_w + m - 1) / m) * (m + 2) * (m + 2); };
  return products(3) < products(2) ? 3 : 2;
}

void winograd_transform_weights(const WinogradGeometry& g, const float* W, float* U, int o0, int o1) {
  TT_WINOGRAD_DISPATCH(transform_weights, g, W, U, o0, o1);
}
void winograd_weight_grad(const WinogradGeometry& g, const float* dU, float* dW, int o0, int o1) {
  TT_WINOGRAD_DISPATCH(weight_grad, g, dU, dW, o0, o1);
}
void winograd_input_transform(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* x, float* V, int n0, int n1) {
  TT_WINOGRAD_DISPATCH(input_transform, ws, g, n, x, V, n0, n1);
}
void winograd_output_transform(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* M, float* y, int n0, int n1) {
  TT_WINOGRAD_DISPATCH(output_transform, ws, g, n, M, y, n0, n1);
}
void winograd_output_adjoint(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* dy, float* dM, int n0, int n1) {
  TT_WINOGRAD_DISPATCH(output_adjoint, ws, g, n, dy, dM, n0, n1);
}
void winograd_input_adjoint(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* dV, float* dx, int n0, int n1) {
  TT_WINOGRAD_DISPATCH(input_adjoint, ws, g, n, dV, dx, n0, n1);
}

int winograd_product_items(const WinogradGeometry& g, int threads) { return g.points() * column_blocks(g, threads); }

void winograd_forward_products(const WinogradGeometry& g, int n, const float* V, const float* U, float* M,
                               int threads, int i0, int i1) {
  const int C = g.channels, O = g.out_channels, S = column_blocks(g, threads);
  const int64_t T = n * g.tiles();
  for (int item = i0; item < i1; ++item) {
    const int xi = item / S, j = item % S;
    const int64_t c0 = int64_t(O) * j / S, c1 = int64_t(O) * (j + 1) / S;
    GemmArgs p;  // M_xi[:, c0:c1] (T, cols) = V_xi (T, C) U_xi[c0:c1, :]^T (C, cols)
    p.trans_b = true, p.m = T, p.n = c1 - c0, p.k = C, p.lda = C, p.ldb = C, p.ldc = O;
    gemm_fast(p, V + xi * g.v_plane(n), U + xi * g.u_plane() + c0 * C, M + xi * g.m_plane(n) + c0);
  }
}

void winograd_backward_products(WinogradWorkspace& ws, const WinogradGeometry& g, int n, const float* V,
                                const float* dM, const float* U, float* dU, float* dV, int threads, int i0, int i1) {
  const int C = g.channels, O = g.out_channels, S = column_blocks(g, threads);
  const int64_t T = n * g.tiles();
  float* dMT = grown(&ws.mt, T * O);
  int transposed = -1;  // the coordinate dMT holds (within this call)
  for (int item = i0; item < i1; ++item) {
    const int xi = item / S, j = item % S;
    const int64_t c0 = int64_t(C) * j / S, c1 = int64_t(C) * (j + 1) / S;
    const float* Vxi = V + xi * g.v_plane(n);
    const float* dMxi = dM + xi * g.m_plane(n);
    if (transposed != xi) transpose(dMxi, T, O, O, dMT, T), transposed = xi;
    GemmArgs w;  // dU_xi[:, c0:c1] (O, cols) = dM_xi^T (O, T) V_xi[:, c0:c1] (T, cols)
    w.m = O, w.n = c1 - c0, w.k = T, w.lda = T, w.ldb = C, w.ldc = C;
    gemm_fast(w, dMT, Vxi + c0, dU + xi * g.u_plane() + c0);
    if (!dV) continue;
    GemmArgs d;  // dV_xi[:, c0:c1] (T, cols) = dM_xi (T, O) U_xi[:, c0:c1] (O, cols)
    d.m = T, d.n = c1 - c0, d.k = O, d.lda = O, d.ldb = C, d.ldc = C;
    gemm_fast(d, dMxi, U + xi * g.u_plane() + c0, dV + xi * g.v_plane(n) + c0);
  }
}

}  // namespace transteleop
