// What a convolution backend gets from its layer (Conv2d or ConvTranspose2d, nn/layers/): the
// geometry, the parameters, and the gradients its backward adds into. The layer keeps the
// contract (shapes, the Cache) and picks the backend; each backend (conv2d_*.h,
// conv_transpose2d_*.h, conv_primitive_backend.h) runs one way of computing it.
#pragma once

#include <variant>

#include "nn/tensor.h"

namespace transteleop {

// The backends a convolution layer can run on; the layer's Cache records the forward's.
enum class ConvBackend {
  kReference,   // direct loops, any type (the double path, and ExecContext::fast = false)
  kDirect,      // SIMD loops for thin stride-1 unpadded layers (conv2d_direct.h)
  kGemm,        // im2col + GEMM (conv2d_gemm.h, conv_transpose2d_gemm.h)
  kPrimitives,  // oneDNN's primitives, direct or Winograd (conv_primitive_backend.h)
  kWinograd,    // our Winograd F(2x2, 3x3) / F(3x3, 3x3) (conv2d_winograd.h)
};

// A layer's parameters. W: Conv2d (Cout, Cin, k, k); ConvTranspose2d (Cin, Cout, k, k), as in
// PyTorch. b: (Cout), empty when has_bias is false.
template <typename T>
struct ConvParamsT {
  int in_channels, out_channels, kernel, stride, padding;
  bool has_bias;
  const TensorT<T>& W;
  const TensorT<T>& b;
};
using ConvParams = ConvParamsT<float>;

// Where a backward adds the parameter gradients (+=): dW as W, db as b (untouched without bias).
template <typename T>
struct ConvGradsT {
  TensorT<T>& dW;
  TensorT<T>& db;
};
using ConvGrads = ConvGradsT<float>;

// The alternative S of a layer Cache's backend-state variant: made when it holds another, kept
// when it holds S (whose buffers grow only, so a steady-state forward reuses them).
template <typename S, typename... Alternatives>
S& backend_state(std::variant<Alternatives...>* v) {
  if (!std::holds_alternative<S>(*v)) v->template emplace<S>();
  return std::get<S>(*v);
}

// The taps of output pixel (oh, ow) of L's k x k window, stride s, zero padding p, over an H x W
// plane: calls f(i, j, h, w) for each kernel offset (i, j), rows before columns, whose pixel
// (h, w) = (oh*s - p + i, ow*s - p + j) lies inside the plane (the padding adds nothing). A
// convolution taps input pixels from an output pixel; a transposed one, output from input.
template <typename T, typename F>
void for_each_tap(const ConvParamsT<T>& L, int oh, int ow, int H, int W, F f) {
  for (int i = 0; i < L.kernel; ++i) {
    const int h = oh * L.stride - L.padding + i;
    if (h < 0 || h >= H) continue;
    for (int j = 0; j < L.kernel; ++j) {
      const int w = ow * L.stride - L.padding + j;
      if (w < 0 || w >= W) continue;
      f(i, j, h, w);
    }
  }
}

inline const char* conv_backend_name(ConvBackend b) {
  switch (b) {
    case ConvBackend::kReference: return "reference";
    case ConvBackend::kDirect: return "direct";
    case ConvBackend::kGemm: return "im2col + GEMM";
    case ConvBackend::kPrimitives: return "oneDNN primitives";
    case ConvBackend::kWinograd: return "our Winograd";
  }
  return "?";
}

}  // namespace transteleop
