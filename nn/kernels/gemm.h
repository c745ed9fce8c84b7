// Row-major matrix product C (M, N) = alpha * op(A) * op(B) + beta * C, op = transpose or not.
// A is (M, K) (or (K, M) when trans_a), B is (K, N) (or (N, K) when trans_b); ld* = row strides.
// Single-threaded: callers split work across the thread pool themselves (static split, so the
// summation order, and the result, do not depend on timing).
#pragma once

#include <cstdint>
#include <memory>

namespace transteleop {

struct GemmArgs {
  bool trans_a = false, trans_b = false;
  int64_t m = 0, n = 0, k = 0;
  int64_t lda = 0, ldb = 0, ldc = 0;
  float alpha = 1.f, beta = 0.f;
};

// The simple triple loop (the reference the fast kernel is tested against; also the double path).
template <typename T>
void gemm_reference(const GemmArgs& g, const T* a, const T* b, T* c);

// oneDNN's JIT sgemm (faster than OpenBLAS on the AVX-512 machine, as fast on the AVX2 one:
// docs/performance.md).
void gemm_fast(const GemmArgs& g, const float* a, const float* b, float* c);

// Optional bf16 copies of a gemm_bf16 operand, in the same layout and with the same leading
// dimension as the fp32 operand (e.g. a layer's weights, converted once per forward and reused by
// every product of the forward and the backward). Null = gemm_bf16 converts the fp32 operand.
struct Bf16Operands {
  const uint16_t* a = nullptr;
  const uint16_t* b = nullptr;
};

// Whether oneDNN has bf16 matrix kernels on this CPU (AVX-512 and up); false = gemm_bf16 emulates.
bool bf16_kernels_native();

// Rounds n floats to bf16 (round to nearest even).
void convert_to_bf16(const float* x, int64_t n, uint16_t* out);

// One thread's gemm_bf16 state: oneDNN matmul primitives per shape and the grow-only conversion
// buffers, so steady-state calls do not allocate. Made empty; filled at first use; used by one
// thread at a time (ExecContext::workspace holds one per pool thread).
class GemmBf16Workspace {
 public:
  GemmBf16Workspace();
  ~GemmBf16Workspace();
  GemmBf16Workspace(const GemmBf16Workspace&) = delete;
  GemmBf16Workspace& operator=(const GemmBf16Workspace&) = delete;
  // Emulate the product even where oneDNN has bf16 kernels (tests run both paths).
  void force_emulation(bool on) { force_emulation_ = on; }
  bool emulation_forced() const { return force_emulation_; }
  struct State;
  State& state();

 private:
  std::unique_ptr<State> state_;
  bool force_emulation_ = false;
};

// bf16 inputs, fp32 accumulation and output: operands without a bf16 copy are rounded to bf16
// (round to nearest even, layout kept) into ws's grow-only buffers; the product is oneDNN's bf16
// matmul with the transposes expressed as strides (primitives cached in ws per shape). alpha must
// be 1, beta 0 or 1. On CPUs without oneDNN bf16 kernels (below AVX-512), or when ws forces it,
// the product is emulated: the rounded operands are widened to fp32 and multiplied by gemm_fast.
void gemm_bf16(GemmBf16Workspace& ws, const GemmArgs& g, const float* a, const float* b, float* c,
               Bf16Operands pre = {});
// The same, once (tests): a workspace of its own for this call.
void gemm_bf16(const GemmArgs& g, const float* a, const float* b, float* c, Bf16Operands pre = {});

// Dispatch on the precision/path flags (double always takes the reference; ws and pre are used by
// the bf16 path only; ws is the calling thread's).
template <typename T>
inline void gemm(GemmBf16Workspace& ws, bool fast, bool bf16, const GemmArgs& g, const T* a, const T* b, T* c,
                 Bf16Operands pre = {}) {
  if constexpr (sizeof(T) == sizeof(float)) {
    if (fast) {
      if (bf16)
        gemm_bf16(ws, g, a, b, c, pre);
      else
        gemm_fast(g, a, b, c);
      return;
    }
  }
  (void)ws, (void)pre;
  gemm_reference(g, a, b, c);
}

}  // namespace transteleop
