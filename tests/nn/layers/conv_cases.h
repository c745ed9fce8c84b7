// The cases of Conv2d and ConvTranspose2d layers and their oneDNN primitive paths against the
// reference loops, shared by the two layers' tests.
#pragma once

#include <string>

#include "nn/kernels/conv_primitive.h"
#include "nn/kernels/gemm.h"
#include "tests/nn/layer_test.h"

namespace transteleop::testing {

// The case of conv or deconv layer L on an input of x_shape; *cache, when given, holds what the
// last forward chose.
template <template <typename> class Layer, typename T>
LayerCase<T> conv_case(const std::string& kind, Layer<T>& L, const Shape& x_shape,
                       typename Layer<T>::Cache* cache = nullptr) {
  std::string name = kind + "(" + std::to_string(L.in_channels) + "->" +
                     std::to_string(L.out_channels) + ", k" + std::to_string(L.kernel) + " s" +
                     std::to_string(L.stride) + " p" + std::to_string(L.padding);
  if constexpr (requires { L.output_padding; }) name += " op" + std::to_string(L.output_padding);
  name += L.has_bias ? ", bias)" : ")";
  return unary_case(name, L, x_shape, uniform_fill(), cache);
}

// Runs lc in the reference loops, the fast path, bf16, and the fast path with its backward forced
// onto the primitives and onto im2col (either may be this CPU's default behind a primitive
// forward): fp32 within 1e-5 of the reference, bf16 within 2e-2, and bf16 really used. Each
// path takes the primitives (backend, in the case's cache, says which the last forward took) iff
// conv_primitive_usable says so for the shape ps; CPUs below AVX-512 have no bf16 primitives,
// so the bf16 path then takes im2col + GEMM. Returns whether ps is usable.
inline bool check_primitive_paths(LayerCase<float>& lc, const ConvBackend& backend,
                                  const ConvPrimitiveShape& ps, ThreadPool* pool, Rng* rng,
                                  const std::string& what) {
  ExecContext ref(pool), fast(pool), bf16(pool), back_prim(pool), back_gemm(pool);
  ref.fast = false;
  // (3x3 stride-1 convs would take our Winograd kernels on AVX2 CPUs; bf16 takes none.)
  fast.winograd = back_prim.winograd = back_gemm.winograd = false;
  bf16.bf16 = true;
  back_prim.conv_backward = ExecContext::ConvBackward::kPrimitives;
  back_gemm.conv_backward = ExecContext::ConvBackward::kGemm;
  const bool usable = conv_primitive_usable(ps, pool->num_threads());
  ConvPrimitiveShape ps16 = ps;
  ps16.bf16 = true;
  const bool usable16 = conv_primitive_usable(ps16, pool->num_threads());
  EXPECT_EQ(usable16, usable && bf16_kernels_native()) << what;
  auto took_primitives = [&backend, &what](bool expected) {
    return [&backend, &what, expected] {
      EXPECT_EQ(backend == ConvBackend::kPrimitives, expected)
          << "the layer takes the primitive path iff usable, " << what;
    };
  };
  const auto runs = check_paths(
      lc, rng,
      {{"reference", &ref},
       {"fast", &fast, 1e-5, took_primitives(usable)},
       {"bf16", &bf16, 2e-2, took_primitives(usable16)},
       {"backward forced onto the primitives", &back_prim, 1e-5, took_primitives(usable)},
       {"backward forced onto im2col", &back_gemm, 1e-5, took_primitives(usable)}},
      what);
  EXPECT_GT(max_rel_diff(runs[2].y[0], runs[1].y[0]), 0) << "bf16 really was used, " << what;
  return usable;
}

}  // namespace transteleop::testing
