// The engine's matrix-vector kernels (runtime/gemv.h) against a double-precision product, on
// shapes that exercise the four-row blocks, the leftover rows, the 32- and 64-column steps and
// the leftover columns, and on row ranges that do not start at a block boundary.
#include "runtime/gemv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "nn/kernels/gemm.h"
#include "runtime/bf16.h"
#include "runtime/engine.h"

namespace transteleop {
namespace {

struct Case {
  int64_t rows, cols, row0, row1;
};

const Case kCases[] = {{1, 1, 0, 1},     {3, 31, 0, 3},     {4, 32, 0, 4},    {5, 33, 0, 5},
                       {7, 64, 1, 7},    {9, 95, 2, 9},     {16, 96, 3, 14},  {13, 127, 0, 13},
                       {8, 200, 0, 8},   {37, 1029, 5, 36}, {6, 18432, 0, 6}};

std::vector<float> random_values(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<float> v(n);
  for (float& x : v) x = u(rng);
  return v;
}

// Checks y[row0, row1) against sum_i W[o][i] x[i] + bias[o] in double and that the rows outside
// the range are untouched.
void expect_product(const Case& c, const std::vector<float>& W, const std::vector<float>& x,
                    const std::vector<float>& bias, const std::vector<float>& y, const char* what) {
  for (int64_t o = 0; o < c.rows; ++o) {
    if (o < c.row0 || o >= c.row1) {
      EXPECT_EQ(y[size_t(o)], -7.f) << what << ": row " << o << " outside the range was written";
      continue;
    }
    double ref = bias[size_t(o)], mag = std::fabs(ref);
    for (int64_t i = 0; i < c.cols; ++i) {
      ref += double(W[size_t(o * c.cols + i)]) * x[size_t(i)];
      mag += std::fabs(double(W[size_t(o * c.cols + i)]) * x[size_t(i)]);
    }
    EXPECT_NEAR(y[size_t(o)], ref, 1e-5 * mag + 1e-6)
        << what << ": " << c.rows << "x" << c.cols << " row " << o;
  }
}

TEST(Gemv, F32AndBf16EmulatedMatchADoubleProduct) {
  for (const Case& c : kCases) {
    std::vector<float> W = random_values(size_t(c.rows * c.cols), 1);
    std::vector<float> x = random_values(size_t(c.cols), 2);
    const std::vector<float> bias = random_values(size_t(c.rows), 3);
    std::vector<float> y(size_t(c.rows), -7.f);
    gemv_f32(W.data(), x.data(), bias.data(), c.cols, c.row0, c.row1, y.data());
    expect_product(c, W, x, bias, y, "gemv_f32");

    // bf16 weights: the product of their exact values with a bf16-exact x.
    std::vector<uint16_t> w16(W.size()), x16(x.size());
    round_to_bf16_in_place(W.data(), int64_t(W.size()), w16.data());
    round_to_bf16_in_place(x.data(), int64_t(x.size()), x16.data());
    std::fill(y.begin(), y.end(), -7.f);
    gemv_bf16_emulated(w16.data(), x.data(), bias.data(), c.cols, c.row0, c.row1, y.data());
    expect_product(c, W, x, bias, y, "gemv_bf16_emulated");
    if (cpu_has_native_bf16()) {
      std::fill(y.begin(), y.end(), -7.f);
      gemv_bf16_native(w16.data(), x16.data(), bias.data(), c.cols, c.row0, c.row1, y.data());
      expect_product(c, W, x, bias, y, "gemv_bf16_native");
    }
  }
}

}  // namespace
}  // namespace transteleop
