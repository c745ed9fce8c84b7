#include "nn/kernels/gemm.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "core/rng.h"

namespace transteleop {
namespace {

std::vector<float> bf16_rounded(const std::vector<float>& x) {
  std::vector<uint16_t> h(x.size());
  convert_to_bf16(x.data(), int64_t(x.size()), h.data());
  std::vector<float> out(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const uint32_t u = uint32_t(h[i]) << 16;
    std::memcpy(&out[i], &u, 4);
  }
  return out;
}

// gemm_bf16, native (oneDNN's bf16 matmul, AVX-512) or emulated (below AVX-512), is the product
// of the bf16-rounded operands with fp32 accumulation: against a double product of the rounded
// operands, to fp32 summation error; and not the fp32 product. Transposes, row strides wider
// than the rows, beta 0 and 1, and pre-converted operands.
TEST(GemmTest, Bf16IsTheProductOfTheRoundedOperands) {
  Rng rng(21);
  for (int trial = 0; trial < 12; ++trial) {
    GemmArgs g;
    g.trans_a = rng.bernoulli(0.5), g.trans_b = rng.bernoulli(0.5);
    g.m = 1 + int64_t(rng.index(40)), g.n = 1 + int64_t(rng.index(40)), g.k = 1 + int64_t(rng.index(70));
    const int64_t a_rows = g.trans_a ? g.k : g.m, a_cols = g.trans_a ? g.m : g.k;
    const int64_t b_rows = g.trans_b ? g.n : g.k, b_cols = g.trans_b ? g.k : g.n;
    g.lda = a_cols + int64_t(rng.index(3)), g.ldb = b_cols + int64_t(rng.index(3)), g.ldc = g.n + int64_t(rng.index(3));
    g.beta = rng.bernoulli(0.5) ? 1.f : 0.f;
    std::vector<float> a(a_rows * g.lda), b(b_rows * g.ldb), c0(g.m * g.ldc);
    for (float& v : a) v = float(rng.uniform(-1, 1));
    for (float& v : b) v = float(rng.uniform(-1, 1));
    for (float& v : c0) v = float(rng.uniform(-1, 1));
    const std::vector<float> a16 = bf16_rounded(a), b16 = bf16_rounded(b);
    std::vector<double> expect(g.m * g.ldc), scale(g.m * g.ldc);
    for (int64_t i = 0; i < g.m; ++i)
      for (int64_t j = 0; j < g.n; ++j) {
        double sum = 0, mag = 0;
        for (int64_t p = 0; p < g.k; ++p) {
          const double av = g.trans_a ? a16[p * g.lda + i] : a16[i * g.lda + p];
          const double bv = g.trans_b ? b16[j * g.ldb + p] : b16[p * g.ldb + j];
          sum += av * bv, mag += std::abs(av * bv);
        }
        expect[i * g.ldc + j] = sum + g.beta * c0[i * g.ldc + j];
        scale[i * g.ldc + j] = mag + std::abs(c0[i * g.ldc + j]);
      }
    // The second run passes a pre-converted copy of B, as the layers do with their weights.
    std::vector<uint16_t> b_pre(b.size());
    convert_to_bf16(b.data(), int64_t(b.size()), b_pre.data());
    for (int pre = 0; pre < 2; ++pre) {
      std::vector<float> c = c0, c32 = c0;
      gemm_bf16(g, a.data(), b.data(), c.data(), Bf16Operands{nullptr, pre ? b_pre.data() : nullptr});
      gemm_fast(g, a.data(), b.data(), c32.data());
      double worst = 0, from_fp32 = 0;
      for (int64_t i = 0; i < g.m; ++i)
        for (int64_t j = 0; j < g.n; ++j) {
          const int64_t at = i * g.ldc + j;
          worst = std::max(worst, std::abs(c[at] - expect[at]) / (scale[at] + 1e-30));
          from_fp32 = std::max(from_fp32, std::abs(double(c[at]) - c32[at]));
        }
      EXPECT_LT(worst, 1e-5) << "trial " << trial << " pre " << pre << " (bf16 kernels "
                             << (bf16_kernels_native() ? "native" : "emulated") << ")";
      EXPECT_GT(from_fp32, 0) << "trial " << trial << ": the operands were not rounded";
    }
  }
}

}  // namespace
}  // namespace transteleop
