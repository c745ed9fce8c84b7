// oneDNN's direct convolution primitives (forward, backward data, backward weights; fp32 or bf16
// inputs with fp32 accumulation) for Conv2d and ConvTranspose2d on one thread's chunk of images.
// Our tensors stay NCHW; each call reorders its inputs into the blocked layouts the JIT kernels
// want (nChw16c, OIhw16i16o, ...) and its output back. They are faster than the im2col + sgemm
// path in fp32 and more so in bf16 for the encoder/decoder shapes (>= 16 channels on both sides;
// docs/performance.md); thin layers (1 input or output channel) stay on im2col + GEMM.
//
// Primitives, reorders and the blocked activation buffers are cached per shape in a
// ConvPrimitiveWorkspace, one per calling thread, owned by the caller (ExecContext::workspace):
// grow-only, so steady-state calls create nothing, and an inference engine warms it with one
// forward at load. Weights are reordered once per forward into the layer's ConvPrimitiveWeights
// and reused by the backward.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace transteleop {

// One thread's convolution call. Conv: x (n, in_channels, in_h, in_w) -> y (n, out_channels, out_h,
// out_w), W (out, in, k, k). Transposed: x -> y is the deconvolution, W (in, out, k, k) as in
// PyTorch. Padding `pad` on the top/left; the bottom/right padding follows from the sizes (for a
// transposed conv it absorbs output_padding).
struct ConvPrimitiveShape {
  bool transposed = false;
  bool bf16 = false;
  int n = 0, in_channels = 0, in_h = 0, in_w = 0;
  int out_channels = 0, out_h = 0, out_w = 0;
  int kernel = 0, stride = 1, pad = 0;
  // Ask for oneDNN's Winograd F(4x4, 3x3) kernels (3x3, stride 1, fp32): faster than the direct
  // ones on the 512-channel 8x8 -> 6x6 residual convs, with rounding differences of about 1e-6 of
  // the output scale. Shapes without a Winograd kernel take the direct ones.
  bool winograd = false;
  // OpenMP team size of the call: 1 = this thread alone (the layers split the batch over their
  // pool); > 1 = one whole-batch call that oneDNN spreads over a team of that many threads.
  int omp_threads = 1;
};

// A 64-byte aligned grow-only byte buffer (oneDNN's JIT kernels prefer aligned operands).
class AlignedBytes {
 public:
  void* reserve(int64_t bytes) {
    if (int64_t(storage_.size()) < bytes + 64) storage_.resize(bytes + 64);
    const auto p = reinterpret_cast<uintptr_t>(storage_.data());
    return storage_.data() + ((64 - p % 64) % 64);
  }
  void* data() { return reserve(0); }
  const void* data() const { return const_cast<AlignedBytes*>(this)->reserve(0); }

 private:
  std::vector<uint8_t> storage_;
};

// A layer's weights in the layouts of its forward and backward-data primitives.
struct ConvPrimitiveWeights {
  AlignedBytes forward, backward_data;
  bool shared = false;    // backward data uses the forward copy (same layout)
  bool backward_ready = false;  // shared, or backward_data made (conv_primitive_prepare_weights)
  bool prepared = false;  // set by conv_primitive_prepare_weights (the layer took this path)
};

// One thread's oneDNN state: engine, stream, the primitives and reorders per shape, the blocked
// activation buffers and the scratchpad. Made empty (no oneDNN call); filled at first use. Used by
// one thread at a time.
class ConvPrimitiveWorkspace {
 public:
  ConvPrimitiveWorkspace();
  ~ConvPrimitiveWorkspace();
  ConvPrimitiveWorkspace(const ConvPrimitiveWorkspace&) = delete;
  ConvPrimitiveWorkspace& operator=(const ConvPrimitiveWorkspace&) = delete;
  struct State;
  State& state();

 private:
  std::unique_ptr<State> state_;
};

// Whether the primitives take this layer at all (both sides >= 16 channels, the blocking unit).
bool conv_primitive_wanted(const ConvPrimitiveShape& s);
// Whether a layer whose forward runs on the primitives should run its backward passes on them
// too. False for fp32 3x3 stride-2 layers (the encoder's downsampling convs, the decoder's
// deconvs) on CPUs where oneDNN has no AVX-512 kernels: there its `jit:avx2` backward weights is
// slower than its forward, and the layers' im2col + sgemm backward is faster over the compact
// step's eight such layers (bench/conv.cc; figures in docs/performance.md). Their forward stays on
// the primitives, faster or equal there. On AVX-512 the primitives are faster in all three passes.
bool conv_primitive_backward_preferred(const ConvPrimitiveShape& s);
// Whether oneDNN provides all three primitives for this shape (creates and caches them in ws).
bool conv_primitive_supported(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s);

// Whether the primitives take the whole batch s.n split over `threads` the way
// ThreadPool::parallel_for splits it (wanted, and supported for every chunk size).
bool conv_primitive_usable(ConvPrimitiveWorkspace& ws, ConvPrimitiveShape s, int threads);

// Whether shape s runs on the Winograd kernels (asked for, and oneDNN has them for it).
bool conv_primitive_is_winograd(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s);

// The same three questions asked once (tests, benchmarks): each call builds the primitives in a
// workspace of its own.
bool conv_primitive_supported(const ConvPrimitiveShape& s);
bool conv_primitive_usable(ConvPrimitiveShape s, int threads);
bool conv_primitive_is_winograd(const ConvPrimitiveShape& s);
// Whether oneDNN has Winograd kernels on this CPU at all (oneDNN 2.6: AVX-512 only; on AVX2 CPUs
// every conv takes the direct kernels, and asking for Winograd changes nothing).
bool conv_winograd_available();
// The instruction set oneDNN's JIT kernels use on this CPU, e.g. "avx512_core_bf16", "avx2".
const char* onednn_cpu_isa();

// Reorders the plain weights W into *w for the primitives of every chunk of the batch s.n split
// over `threads` (the weight layouts are fixed per layer geometry). Requires conv_primitive_usable.
// Without `backward_data` only the forward's copy is made (the backward will not run on the
// primitives).
void conv_primitive_prepare_weights(ConvPrimitiveWorkspace& ws, ConvPrimitiveShape s, int threads, const float* W,
                                    ConvPrimitiveWeights* w, bool backward_data = true);

// y = conv(x) (no bias). ws: the calling thread's.
void conv_primitive_forward(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s, const float* x,
                            const ConvPrimitiveWeights& w, float* y);
// dW = the weight gradient of this chunk in the plain layout of W (overwritten, not added), and,
// unless dx is null, dx = conv^T(dy), the gradient with respect to x (overwritten). dy is
// reordered once for both when the two primitives take the same layout.
void conv_primitive_backward(ConvPrimitiveWorkspace& ws, const ConvPrimitiveShape& s, const float* x,
                             const float* dy, const ConvPrimitiveWeights& w, float* dW, float* dx);

}  // namespace transteleop
