// gemm_bf16: fp32 operands rounded to bf16, multiplied by oneDNN's matmul primitive with fp32
// accumulation and output (AVX512-BF16 where the CPU has it, emulated by oneDNN on other AVX-512
// CPUs). oneDNN 2.6 has no bf16 matmul below AVX-512 (AVX2-only CPUs such as AMD Zen 3): there
// the bf16 operands are widened back to fp32 (exactly) and multiplied by the fp32 sgemm, the same
// numerics as the bf16 kernels up to summation order, and slower than plain fp32. The operands
// keep their storage layout: a transposed operand is described to oneDNN by its strides, so
// conversion is a contiguous pass and pre-converted operands (Bf16Operands) are used as they are.
// Primitives are cached per shape in the caller's GemmBf16Workspace, conversion buffers grow only,
// so steady-state calls do not allocate.
#include <cstring>
#include <map>
#include <tuple>
#include <vector>

#include <dnnl.hpp>

#include "core/error.h"
#include "nn/kernels/gemm.h"

extern "C" void omp_set_num_threads(int);

namespace transteleop {

namespace {

// Round to nearest even (NaN inputs do not occur in training; they would stay NaN-ish).
inline uint16_t to_bf16(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}

// Converts the stored (rows, cols) block of X with row stride ld into a dense (rows, cols) array.
void convert_block(const float* x, int64_t ld, int64_t rows, int64_t cols, uint16_t* out) {
  for (int64_t r = 0; r < rows; ++r) convert_to_bf16(x + r * ld, cols, out + r * cols);
}

// An operand x (rows, cols; row stride *ld) as bf16: pre, the caller's rounded copy with the same
// stride, else x rounded into buf (grow-only), *ld then set to its packed stride cols.
const uint16_t* bf16_operand(const uint16_t* pre, const float* x, int64_t rows, int64_t cols,
                             std::vector<uint16_t>* buf, int64_t* ld) {
  if (pre) return pre;
  if (int64_t(buf->size()) < rows * cols) buf->resize(rows * cols);
  convert_block(x, *ld, rows, cols, buf->data());
  *ld = cols;
  return buf->data();
}

struct Entry {
  bool emulated = false;  // no bf16 matmul on this CPU: widen to fp32 and use gemm_fast
  dnnl::matmul prim;
  dnnl::memory a, b, c;
};

// (m, n, k, lda, ldb, ldc, trans_a, trans_b, accumulate); lda/ldb are those of the bf16 arrays.
using Key = std::tuple<int64_t, int64_t, int64_t, int64_t, int64_t, int64_t, bool, bool, bool>;

}  // namespace

struct GemmBf16Workspace::State {
  dnnl::engine engine{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream{engine};
  std::map<Key, Entry> cache;
  std::vector<uint16_t> a, b;
  std::vector<float> wide_a, wide_b;  // the emulated path's fp32 copies of the bf16 operands
};

GemmBf16Workspace::GemmBf16Workspace() = default;
GemmBf16Workspace::~GemmBf16Workspace() = default;

GemmBf16Workspace::State& GemmBf16Workspace::state() {
  if (!state_) state_ = std::make_unique<State>();
  return *state_;
}

namespace {

// Strides of op(X) (rows, cols) stored with row stride ld, transposed or not.
dnnl::memory::dims strides(bool trans, int64_t ld) {
  return trans ? dnnl::memory::dims{1, ld} : dnnl::memory::dims{ld, 1};
}

// bf16 -> fp32 is exact: the bf16 bits are the high half of the float.
void widen_block(const uint16_t* x, int64_t ld, int64_t rows, int64_t cols, float* out) {
  for (int64_t r = 0; r < rows; ++r) {
    const uint16_t* xr = x + r * ld;
    float* o = out + r * ld;
    for (int64_t c = 0; c < cols; ++c) {
      const uint32_t u = uint32_t(xr[c]) << 16;
      std::memcpy(o + c, &u, 4);
    }
  }
}

// The primitive of key, or an emulated entry when oneDNN has no bf16 matmul for this CPU.
Entry make_entry(const dnnl::engine& engine, const GemmArgs& g, int64_t lda, int64_t ldb, bool accumulate) {
  using dt = dnnl::memory::data_type;
  dnnl::memory::desc ad({g.m, g.k}, dt::bf16, strides(g.trans_a, lda));
  dnnl::memory::desc bd({g.k, g.n}, dt::bf16, strides(g.trans_b, ldb));
  dnnl::memory::desc cd({g.m, g.n}, dt::f32, dnnl::memory::dims{g.ldc, 1});
  dnnl::primitive_attr attr;
  if (accumulate) {
    dnnl::post_ops po;
    po.append_sum(1.f);
    attr.set_post_ops(po);
  }
  try {
    dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(ad, bd, cd), attr, engine);
    return Entry{false, dnnl::matmul(pd), dnnl::memory(ad, engine, nullptr), dnnl::memory(bd, engine, nullptr),
                 dnnl::memory(cd, engine, nullptr)};
  } catch (const dnnl::error& e) {
    TT_CHECK(e.status == dnnl_unimplemented, "oneDNN bf16 matmul (", g.m, "x", g.n, "x", g.k,
             ") could not be created: ", e.what());
    Entry emulated;
    emulated.emulated = true;
    return emulated;
  }
}

}  // namespace

bool bf16_kernels_native() {
  static const bool native = [] {
    const dnnl::engine engine(dnnl::engine::kind::cpu, 0);
    GemmArgs g;
    g.m = g.n = g.k = 16;
    g.lda = g.ldb = g.ldc = 16;
    return !make_entry(engine, g, 16, 16, false).emulated;
  }();
  return native;
}

void convert_to_bf16(const float* x, int64_t n, uint16_t* out) {
  for (int64_t i = 0; i < n; ++i) out[i] = to_bf16(x[i]);
}

void gemm_bf16(const GemmArgs& g, const float* a, const float* b, float* c, Bf16Operands pre) {
  GemmBf16Workspace ws;
  gemm_bf16(ws, g, a, b, c, pre);
}

void gemm_bf16(GemmBf16Workspace& ws, const GemmArgs& g, const float* a, const float* b, float* c,
               Bf16Operands pre) {
  if (g.m == 0 || g.n == 0) return;
  TT_CHECK(g.alpha == 1.f && (g.beta == 0.f || g.beta == 1.f), "gemm_bf16 supports alpha 1, beta 0/1");
  omp_set_num_threads(1);  // the primitives run on the calling thread alone (see gemm_fast)
  GemmBf16Workspace::State& s = ws.state();
  // Stored shapes: A is (m, k), or (k, m) when transposed; B is (k, n), or (n, k).
  const int64_t a_rows = g.trans_a ? g.k : g.m, a_cols = g.trans_a ? g.m : g.k;
  const int64_t b_rows = g.trans_b ? g.n : g.k, b_cols = g.trans_b ? g.k : g.n;
  int64_t lda = g.lda, ldb = g.ldb;
  const uint16_t* a16 = bf16_operand(pre.a, a, a_rows, a_cols, &s.a, &lda);
  const uint16_t* b16 = bf16_operand(pre.b, b, b_rows, b_cols, &s.b, &ldb);
  const bool accumulate = g.beta == 1.f;
  const Key key{g.m, g.n, g.k, lda, ldb, g.ldc, g.trans_a, g.trans_b, accumulate};
  auto it = s.cache.find(key);
  if (it == s.cache.end()) it = s.cache.emplace(key, make_entry(s.engine, g, lda, ldb, accumulate)).first;
  Entry& e = it->second;
  if (e.emulated || ws.emulation_forced()) {
    // The same layouts and leading dimensions in fp32; the widened values are exactly the bf16
    // ones, so the fp32 products and sums are those of a bf16 kernel with fp32 accumulation.
    if (int64_t(s.wide_a.size()) < a_rows * lda) s.wide_a.resize(a_rows * lda);
    if (int64_t(s.wide_b.size()) < b_rows * ldb) s.wide_b.resize(b_rows * ldb);
    widen_block(a16, lda, a_rows, a_cols, s.wide_a.data());
    widen_block(b16, ldb, b_rows, b_cols, s.wide_b.data());
    GemmArgs w = g;
    w.lda = lda, w.ldb = ldb;
    gemm_fast(w, s.wide_a.data(), s.wide_b.data(), c);
    return;
  }
  e.a.set_data_handle(const_cast<uint16_t*>(a16));
  e.b.set_data_handle(const_cast<uint16_t*>(b16));
  e.c.set_data_handle(c);
  e.prim.execute(s.stream, {{DNNL_ARG_SRC, e.a}, {DNNL_ARG_WEIGHTS, e.b}, {DNNL_ARG_DST, e.c}});
  s.stream.wait();
}

}  // namespace transteleop
