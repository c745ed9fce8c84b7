// FrozenWinograd3x3 (nn/kernels/winograd_frozen.h) against a double-precision direct convolution
// of the reflection-padded input, on even and odd output sizes, padded and unpadded, at 1 and 2
// threads, in every precision this CPU runs: fp32 to a tight bound, the bf16 paths to the bound
// of bf16 operands, and native bf16 against its emulation (the same products) to fp32 rounding.
#include "nn/kernels/winograd_frozen.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace transteleop {
namespace {

struct Case {
  int C, O, H, W, pad;
};

const Case kShapes[] = {{16, 32, 6, 6, 1}, {32, 64, 5, 7, 1}, {16, 32, 8, 9, 0}, {48, 96, 3, 4, 1},
                         {64, 32, 2, 2, 1}};

int reflect(int i, int n) { return i < 0 ? -i : i >= n ? 2 * n - 2 - i : i; }

Tensor random_tensor(const Shape& shape, uint32_t seed) {
  Tensor t;
  t.resize(shape);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (int64_t i = 0; i < t.size(); ++i) t.data()[i] = u(rng);
  return t;
}

// y and sum |W x| per output (the scale of its rounding error), in double.
void reference(const Case& s, const Tensor& x, const Tensor& W, const Tensor& b,
               std::vector<double>* y, std::vector<double>* mag) {
  const int Ho = s.H + 2 * s.pad - 2, Wo = s.W + 2 * s.pad - 2;
  y->assign(size_t(s.O) * Ho * Wo, 0), mag->assign(y->size(), 0);
  for (int o = 0; o < s.O; ++o)
    for (int i = 0; i < Ho; ++i)
      for (int j = 0; j < Wo; ++j) {
        double acc = b.data()[o], m = std::fabs(acc);
        for (int c = 0; c < s.C; ++c)
          for (int ki = 0; ki < 3; ++ki)
            for (int kj = 0; kj < 3; ++kj) {
              const float xv = x.data()[(c * s.H + reflect(i + ki - s.pad, s.H)) * s.W +
                                        reflect(j + kj - s.pad, s.W)];
              const double p = double(W.data()[((o * s.C + c) * 3 + ki) * 3 + kj]) * xv;
              acc += p, m += std::fabs(p);
            }
        (*y)[size_t((o * Ho + i) * Wo + j)] = acc, (*mag)[size_t((o * Ho + i) * Wo + j)] = m;
      }
}

std::vector<float> run(const Case& s, const Tensor& x, const Tensor& W, const Tensor& b,
                       FrozenWinograd3x3::Precision p, int threads) {
  FrozenWinograd3x3 k(W, b, s.H, s.W, s.pad, p);
  EXPECT_EQ(k.out_h(), s.H + 2 * s.pad - 2);
  ThreadPool pool(threads);
  std::vector<float> y(size_t(s.O) * k.out_h() * k.out_w(), std::nanf(""));
  k.forward(&pool, x.data(), y.data());
  k.forward(&pool, x.data(), y.data());  // a second frame on the same buffers gives the same
  return y;
}

TEST(FrozenWinograd3x3, MatchesADirectConvolutionInEveryPrecision) {
  using P = FrozenWinograd3x3::Precision;
  for (const Case& s : kShapes) {
    const std::string where = "C" + std::to_string(s.C) + " O" + std::to_string(s.O) + " " +
                              std::to_string(s.H) + "x" + std::to_string(s.W) + " pad " +
                              std::to_string(s.pad);
    const Tensor x = random_tensor({1, s.C, s.H, s.W}, 1), W = random_tensor({s.O, s.C, 3, 3}, 2),
                 b = random_tensor({s.O}, 3);
    std::vector<double> ref, mag;
    reference(s, x, W, b, &ref, &mag);
    for (int threads : {1, 2}) {
      const std::vector<float> f32 = run(s, x, W, b, P::kF32, threads);
      const std::vector<float> emu = run(s, x, W, b, P::kBf16Emulated, threads);
      for (size_t i = 0; i < ref.size(); ++i) {
        ASSERT_NEAR(f32[i], ref[i], 1e-5 * mag[i]) << where << " fp32, output " << i;
        // bf16 operands (relative error 2^-8 each) through transforms that sum up to 4 terms.
        ASSERT_NEAR(emu[i], ref[i], 0.03 * mag[i]) << where << " bf16 emulated, output " << i;
      }
      if (FrozenWinograd3x3::native_bf16_available()) {
        const std::vector<float> nat = run(s, x, W, b, P::kBf16Native, threads);
        for (size_t i = 0; i < ref.size(); ++i)
          ASSERT_NEAR(nat[i], emu[i], 1e-5 * mag[i]) << where << " bf16 native, output " << i;
      }
    }
  }
}

TEST(FrozenWinograd3x3, RefusesWhatItDoesNotTake) {
  std::string why;
  EXPECT_FALSE(FrozenWinograd3x3::supports(8, 32, 6, 6, 1, &why));
  EXPECT_NE(why.find("input channels 8"), std::string::npos) << why;
  EXPECT_FALSE(FrozenWinograd3x3::supports(16, 48, 6, 6, 1, &why));
  EXPECT_NE(why.find("output channels 48"), std::string::npos) << why;
  EXPECT_FALSE(FrozenWinograd3x3::supports(16, 32, 6, 6, 2, &why));
  EXPECT_TRUE(FrozenWinograd3x3::supports(512, 512, 6, 6, 1, &why)) << why;
  const Tensor W = random_tensor({32, 16, 3, 3}, 1), b = random_tensor({16}, 2);
  EXPECT_THROW(FrozenWinograd3x3(W, b, 6, 6, 1, FrozenWinograd3x3::Precision::kF32), Error);
  if (!FrozenWinograd3x3::native_bf16_available()) {
    const Tensor b32 = random_tensor({32}, 2);
    EXPECT_THROW(FrozenWinograd3x3(W, b32, 6, 6, 1, FrozenWinograd3x3::Precision::kBf16Native), Error);
  }
}

}  // namespace
}  // namespace transteleop
