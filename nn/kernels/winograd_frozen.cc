#include "nn/kernels/winograd_frozen.h"

#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "core/error.h"
#include "nn/kernels/gemm.h"

namespace transteleop {

namespace {

// 16 floats: one AVX-512 register, or two AVX2 ones, as the build's -march allows.
typedef float v16f __attribute__((vector_size(64), aligned(4)));

inline v16f load16(const float* p) {
  v16f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store16(float* p, v16f v) { std::memcpy(p, &v, sizeof v); }

// Tiles of one product block: the accumulators of kTiles tiles x 32 output channels stay in
// registers (18 of AVX-512's 32; AVX2's 16 hold fewer).
#ifdef __AVX512F__
constexpr int kTiles = 9;
#else
constexpr int kTiles = 2;
#endif

// M[t][o0 + 0..31] = sum_c V[t][c] U[c][0..31] for nt tiles, fp32 operands.
template <int NT>
inline void block_f32(const float* U, const float* V, int C, float* M, int O) {
  v16f a[NT][2] = {};
  for (int c = 0; c < C; ++c) {
    const v16f w0 = load16(U + c * 32), w1 = load16(U + c * 32 + 16);
    for (int t = 0; t < NT; ++t) {
      const v16f b = v16f{} + V[t * C + c];
      a[t][0] += b * w0;
      a[t][1] += b * w1;
    }
  }
  for (int t = 0; t < NT; ++t) {
    store16(M + t * O, a[t][0]);
    store16(M + t * O + 16, a[t][1]);
  }
}

template <int NT>
__attribute__((target("avx512f,avx512bf16"))) inline void block_bf16(const uint16_t* U,
                                                                     const uint16_t* V, int C,
                                                                     float* M, int O) {
  __m512 a[NT][2];
  for (int t = 0; t < NT; ++t) a[t][0] = a[t][1] = _mm512_setzero_ps();
  for (int c = 0; c < C; c += 2) {
    const __m512bh w0 = (__m512bh)_mm512_loadu_si512(U + c * 32);
    const __m512bh w1 = (__m512bh)_mm512_loadu_si512(U + c * 32 + 32);
    for (int t = 0; t < NT; ++t) {
      uint32_t pair;
      std::memcpy(&pair, V + t * C + c, sizeof pair);
      const __m512bh b = (__m512bh)_mm512_set1_epi32(int(pair));
      a[t][0] = _mm512_dpbf16_ps(a[t][0], w0, b);
      a[t][1] = _mm512_dpbf16_ps(a[t][1], w1, b);
    }
  }
  for (int t = 0; t < NT; ++t) {
    _mm512_storeu_ps(M + t * O, a[t][0]);
    _mm512_storeu_ps(M + t * O + 16, a[t][1]);
  }
}

template <typename F>
void dispatch_tiles(int nt, F&& f) {
  switch (nt) {
#define TT_TILES_CASE(n) \
  case n:                \
    if constexpr (n <= kTiles) f(std::integral_constant<int, n>{}); \
    break;
    TT_TILES_CASE(1) TT_TILES_CASE(2) TT_TILES_CASE(3) TT_TILES_CASE(4) TT_TILES_CASE(5)
    TT_TILES_CASE(6) TT_TILES_CASE(7) TT_TILES_CASE(8) TT_TILES_CASE(9)
#undef TT_TILES_CASE
    default:
      break;
  }
}

int reflect(int i, int n) {
  if (i < 0) return -i;
  if (i >= n) return 2 * n - 2 - i;
  return i;
}

}  // namespace

bool FrozenWinograd3x3::native_bf16_available() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx512bf16");
}

bool FrozenWinograd3x3::supports(int C, int O, int H, int W, int reflect_pad, std::string* why) {
  std::string reason;
  if (C < 16 || C % 16 != 0) reason = str("input channels ", C, " are not a multiple of 16");
  else if (O < 32 || O % 32 != 0) reason = str("output channels ", O, " are not a multiple of 32");
  else if (reflect_pad != 0 && reflect_pad != 1) reason = str("reflection padding ", reflect_pad);
  else if (reflect_pad == 1 && (H < 2 || W < 2)) reason = "a padded input below 2x2";
  else if (H + 2 * reflect_pad < 3 || W + 2 * reflect_pad < 3) reason = "an input below 3x3";
  if (why) *why = reason;
  return reason.empty();
}

FrozenWinograd3x3::FrozenWinograd3x3(const Tensor& weight, const Tensor& bias, int H, int W,
                                     int reflect_pad, Precision precision)
    : C_(weight.dim(1)), O_(weight.dim(0)), H_(H), W_(W), pad_(reflect_pad), precision_(precision) {
  std::string why;
  if (weight.rank() != 4 || weight.dim(2) != 3 || weight.dim(3) != 3)
    throw Error(str("FrozenWinograd3x3: weight ", weight.shape(), ", expected (O, C, 3, 3)"));
  if (bias.size() != O_) throw Error(str("FrozenWinograd3x3: bias ", bias.shape(), " for ", O_, " outputs"));
  if (!supports(C_, O_, H, W, reflect_pad, &why)) throw Error(str("FrozenWinograd3x3: ", why));
  if (precision == Precision::kBf16Native && !native_bf16_available())
    throw Error("FrozenWinograd3x3: native bf16 needs AVX512-BF16, which this CPU lacks");
  Hp_ = H + 2 * pad_, Wp_ = W + 2 * pad_;
  Ho_ = Hp_ - 2, Wo_ = Wp_ - 2;
  th_ = (Ho_ + 1) / 2, tw_ = (Wo_ + 1) / 2, T_ = th_ * tw_;

  // U = G g G^T per (o, c), in double, G = [1 0 0; 1/2 1/2 1/2; 1/2 -1/2 1/2; 0 0 1].
  const double G[4][3] = {{1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}, {0, 0, 1}};
  std::vector<float> u(size_t(16) * O_ * C_);  // [p][o][c]
  const float* w = weight.data();
  for (int o = 0; o < O_; ++o)
    for (int c = 0; c < C_; ++c) {
      const float* g = w + (int64_t(o) * C_ + c) * 9;
      double tmp[4][3];
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 3; ++j) tmp[i][j] = G[i][0] * g[j] + G[i][1] * g[3 + j] + G[i][2] * g[6 + j];
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          u[(size_t(i * 4 + j) * O_ + o) * C_ + c] =
              float(tmp[i][0] * G[j][0] + tmp[i][1] * G[j][1] + tmp[i][2] * G[j][2]);
    }
  if (precision != Precision::kF32) {
    std::vector<uint16_t> bits(u.size());
    convert_to_bf16(u.data(), int64_t(u.size()), bits.data());
    for (size_t i = 0; i < u.size(); ++i) {
      const uint32_t b = uint32_t(bits[i]) << 16;
      std::memcpy(&u[i], &b, sizeof b);
    }
  }
  const int OB = O_ / 32;
  if (precision == Precision::kBf16Native) {
    U16_ = LargePageBuffer<uint16_t>(u.size());
    for (int p = 0; p < 16; ++p)
      for (int ob = 0; ob < OB; ++ob)
        for (int c = 0; c < C_; ++c)
          for (int k = 0; k < 32; ++k) {
            uint32_t bitsv;
            std::memcpy(&bitsv, &u[(size_t(p) * O_ + ob * 32 + k) * C_ + c], sizeof bitsv);
            // [p][ob][c/2][k][c%2]
            U16_.data()[(((size_t(p) * OB + ob) * (C_ / 2) + c / 2) * 32 + k) * 2 + c % 2] =
                uint16_t(bitsv >> 16);
          }
    V16_.resize(size_t(16) * T_ * C_);
  } else {
    U_ = LargePageBuffer<float>(u.size());
    for (int p = 0; p < 16; ++p)
      for (int ob = 0; ob < OB; ++ob)
        for (int c = 0; c < C_; ++c)
          for (int k = 0; k < 32; ++k)
            U_.data()[((size_t(p) * OB + ob) * C_ + c) * 32 + k] = u[(size_t(p) * O_ + ob * 32 + k) * C_ + c];
  }
  bias_.assign(bias.data(), bias.data() + O_);
  xt_.assign(size_t(Hp_) * Wp_ * C_, 0.f);
  V_.assign(size_t(16) * T_ * C_, 0.f);
  M_.assign(size_t(16) * T_ * O_, 0.f);
}

void FrozenWinograd3x3::input_transform(ThreadPool* pool, const float* x) {
  // The padded input, channels last.
  pool->parallel_for(C_, [&](int64_t c0, int64_t c1, int) {
    for (int64_t c = c0; c < c1; ++c) {
      const float* plane = x + c * H_ * W_;
      for (int yy = 0; yy < Hp_; ++yy) {
        const float* row = plane + reflect(yy - pad_, H_) * W_;
        float* dst = xt_.data() + size_t(yy) * Wp_ * C_ + c;
        for (int xx = 0; xx < Wp_; ++xx) dst[size_t(xx) * C_] = row[reflect(xx - pad_, W_)];
      }
    }
  }, 16);
  // V[i*4 + j][t][c] = (B^T d B)[i][j], B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1], 16 channels
  // at a time; rows and columns beyond the padded input (odd output sizes) are zeros.
  const bool round = precision_ != Precision::kF32;
  pool->parallel_for(T_, [&](int64_t t0, int64_t t1, int) {
    for (int64_t t = t0; t < t1; ++t) {
      const int y0 = int(t / tw_) * 2, x0 = int(t % tw_) * 2;
      for (int c = 0; c < C_; c += 16) {
        v16f d[4][4];
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j)
            d[i][j] = (y0 + i < Hp_ && x0 + j < Wp_)
                          ? load16(xt_.data() + (size_t(y0 + i) * Wp_ + x0 + j) * C_ + c)
                          : v16f{};
        v16f r[4][4];
        for (int j = 0; j < 4; ++j) {
          r[0][j] = d[0][j] - d[2][j];
          r[1][j] = d[1][j] + d[2][j];
          r[2][j] = d[2][j] - d[1][j];
          r[3][j] = d[1][j] - d[3][j];
        }
        for (int i = 0; i < 4; ++i) {
          const v16f v[4] = {r[i][0] - r[i][2], r[i][1] + r[i][2], r[i][2] - r[i][1], r[i][1] - r[i][3]};
          for (int j = 0; j < 4; ++j) store16(V_.data() + (size_t(i * 4 + j) * T_ + t) * C_ + c, v[j]);
        }
      }
      if (round) {
        for (int p = 0; p < 16; ++p) {
          float* v = V_.data() + (size_t(p) * T_ + t) * C_;
          uint16_t* b = V16_.empty() ? nullptr : V16_.data() + (size_t(p) * T_ + t) * C_;
          if (b) {
            convert_to_bf16(v, C_, b);
          } else {  // emulated: the bf16 values, held as fp32
            uint16_t tmp[64];
            for (int c = 0; c < C_; c += 64) {
              const int n = std::min(64, C_ - c);
              convert_to_bf16(v + c, n, tmp);
              for (int k = 0; k < n; ++k) {
                const uint32_t u = uint32_t(tmp[k]) << 16;
                std::memcpy(v + c + k, &u, sizeof u);
              }
            }
          }
        }
      }
    }
  }, 1);
}

void FrozenWinograd3x3::products(ThreadPool* pool) {
  const int OB = O_ / 32;
  const bool native = precision_ == Precision::kBf16Native;
  pool->parallel_for(int64_t(16) * OB, [&](int64_t b0, int64_t b1, int) {
    for (int64_t b = b0; b < b1; ++b) {
      const int p = int(b / OB), ob = int(b % OB);
      float* M = M_.data() + size_t(p) * T_ * O_ + ob * 32;
      for (int t = 0; t < T_; t += kTiles) {
        const int nt = std::min(kTiles, T_ - t);
        if (native) {
          const uint16_t* U = U16_.data() + (size_t(p) * OB + ob) * C_ * 32;
          const uint16_t* V = V16_.data() + (size_t(p) * T_ + t) * C_;
          dispatch_tiles(nt, [&](auto n) { block_bf16<decltype(n)::value>(U, V, C_, M + size_t(t) * O_, O_); });
        } else {
          const float* U = U_.data() + (size_t(p) * OB + ob) * C_ * 32;
          const float* V = V_.data() + (size_t(p) * T_ + t) * C_;
          dispatch_tiles(nt, [&](auto n) { block_f32<decltype(n)::value>(U, V, C_, M + size_t(t) * O_, O_); });
        }
      }
    }
  }, 1);
}

void FrozenWinograd3x3::output_transform(ThreadPool* pool, float* y) {
  // y tile = A^T m A + bias, A^T = [1 1 1 0; 0 1 -1 -1], 16 output channels at a time.
  const int64_t plane = int64_t(Ho_) * Wo_;
  pool->parallel_for(T_, [&](int64_t t0, int64_t t1, int) {
    for (int64_t t = t0; t < t1; ++t) {
      const int y0 = int(t / tw_) * 2, x0 = int(t % tw_) * 2;
      for (int o = 0; o < O_; o += 16) {
        v16f m[4][4];
        for (int p = 0; p < 16; ++p) m[p / 4][p % 4] = load16(M_.data() + (size_t(p) * T_ + t) * O_ + o);
        v16f s[2][4];
        for (int j = 0; j < 4; ++j) {
          s[0][j] = m[0][j] + m[1][j] + m[2][j];
          s[1][j] = m[1][j] - m[2][j] - m[3][j];
        }
        const v16f b = load16(bias_.data() + o);
        for (int i = 0; i < 2; ++i) {
          if (y0 + i >= Ho_) break;
          const v16f out[2] = {s[i][0] + s[i][1] + s[i][2] + b, s[i][1] - s[i][2] - s[i][3] + b};
          for (int j = 0; j < 2; ++j) {
            if (x0 + j >= Wo_) break;
            float* dst = y + int64_t(o) * plane + int64_t(y0 + i) * Wo_ + x0 + j;
            for (int k = 0; k < 16; ++k) dst[k * plane] = out[j][k];
          }
        }
      }
    }
  }, 1);
}

void FrozenWinograd3x3::forward(ThreadPool* pool, const float* x, float* y) {
  input_transform(pool, x);
  products(pool);
  output_transform(pool, y);
}

}  // namespace transteleop
