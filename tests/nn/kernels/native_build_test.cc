// The instruction sets the kernels are compiled for (nn/kernels: direct_conv.h, im2col.h,
// winograd.cc pick their AVX-512 / AVX2 + FMA paths at compile time). A TT_NATIVE build, the
// default and the sanitizer build too, has every one this CPU runs, so the tests here run those
// paths; a TT_NATIVE=OFF build (mixed-CPU clusters, docs/training.md) targets baseline x86-64.
#include <gtest/gtest.h>

#include <cstdio>

namespace transteleop {
namespace {

#if defined(__x86_64__)

#if defined(__AVX2__)
constexpr bool kAvx2 = true;
#else
constexpr bool kAvx2 = false;
#endif
#if defined(__FMA__)
constexpr bool kFma = true;
#else
constexpr bool kFma = false;
#endif
#if defined(__AVX512F__)
constexpr bool kAvx512f = true;
#else
constexpr bool kAvx512f = false;
#endif

TEST(NativeBuild, KernelsAreCompiledForThisCpu) {
  __builtin_cpu_init();
  const bool cpu_avx2 = __builtin_cpu_supports("avx2");
  const bool cpu_fma = __builtin_cpu_supports("fma");
  const bool cpu_avx512f = __builtin_cpu_supports("avx512f");
  std::printf("compiled for: avx2 %d, fma %d, avx512f %d; this CPU: avx2 %d, fma %d, avx512f %d\n",
              kAvx2, kFma, kAvx512f, cpu_avx2, cpu_fma, cpu_avx512f);
  if (TT_NATIVE_BUILD) {
    EXPECT_EQ(kAvx2, cpu_avx2) << "a TT_NATIVE build without -march=native?";
    EXPECT_EQ(kFma, cpu_fma) << "a TT_NATIVE build without -march=native?";
    EXPECT_EQ(kAvx512f, cpu_avx512f) << "a TT_NATIVE build without -march=native?";
  } else {
    EXPECT_FALSE(kAvx2) << "TT_NATIVE=OFF, yet the build targets AVX2 (CMAKE_CXX_FLAGS?)";
    EXPECT_FALSE(kAvx512f) << "TT_NATIVE=OFF, yet the build targets AVX-512 (CMAKE_CXX_FLAGS?)";
  }
}

#endif  // __x86_64__

}  // namespace
}  // namespace transteleop
