// gemm_bf16: fp32 operands rounded to bf16, multiplied by oneDNN's matmul primitive with fp32
// accumulation and output (AVX512-BF16 on this CPU). Primitives are cached per calling thread
// and shape, conversion buffers grow only, so steady-state calls do not allocate.
#include <cstring>
#include <map>
#include <tuple>
#include <vector>

#include <dnnl.hpp>

#include "render/error.h"
#include "train/kernels/gemm.h"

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

// Packs op(X) (rows, cols) into a dense row-major bf16 matrix.
void pack(const float* x, int64_t ld, bool trans, int64_t rows, int64_t cols, uint16_t* out) {
  if (!trans) {
    for (int64_t r = 0; r < rows; ++r)
      for (int64_t c = 0; c < cols; ++c) out[r * cols + c] = to_bf16(x[r * ld + c]);
  } else {
    for (int64_t c = 0; c < cols; ++c)
      for (int64_t r = 0; r < rows; ++r) out[r * cols + c] = to_bf16(x[c * ld + r]);
  }
}

struct Entry {
  dnnl::matmul prim;
  dnnl::memory a, b, c;
};

struct ThreadState {
  dnnl::engine engine{dnnl::engine::kind::cpu, 0};
  dnnl::stream stream{engine};
  std::map<std::tuple<int64_t, int64_t, int64_t, int64_t, bool>, Entry> cache;
  std::vector<uint16_t> a, b;
  ThreadState() { omp_set_num_threads(1); }
};

ThreadState& state() {
  static thread_local ThreadState s;
  return s;
}

}  // namespace

void gemm_bf16(const GemmArgs& g, const float* a, const float* b, float* c) {
  if (g.m == 0 || g.n == 0) return;
  TT_CHECK(g.alpha == 1.f && (g.beta == 0.f || g.beta == 1.f), "gemm_bf16 supports alpha 1, beta 0/1");
  ThreadState& s = state();
  if (int64_t(s.a.size()) < g.m * g.k) s.a.resize(g.m * g.k);
  if (int64_t(s.b.size()) < g.k * g.n) s.b.resize(g.k * g.n);
  pack(a, g.lda, g.trans_a, g.m, g.k, s.a.data());
  pack(b, g.ldb, g.trans_b, g.k, g.n, s.b.data());
  const bool accumulate = g.beta == 1.f;
  auto key = std::make_tuple(g.m, g.n, g.k, g.ldc, accumulate);
  auto it = s.cache.find(key);
  if (it == s.cache.end()) {
    using dt = dnnl::memory::data_type;
    using tag = dnnl::memory::format_tag;
    dnnl::memory::desc ad({g.m, g.k}, dt::bf16, tag::ab);
    dnnl::memory::desc bd({g.k, g.n}, dt::bf16, tag::ab);
    dnnl::memory::desc cd({g.m, g.n}, dt::f32, dnnl::memory::dims{g.ldc, 1});
    dnnl::primitive_attr attr;
    if (accumulate) {
      dnnl::post_ops po;
      po.append_sum(1.f);
      attr.set_post_ops(po);
    }
    dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(ad, bd, cd), attr, s.engine);
    Entry e{dnnl::matmul(pd), dnnl::memory(ad, s.engine, nullptr), dnnl::memory(bd, s.engine, nullptr),
            dnnl::memory(cd, s.engine, nullptr)};
    it = s.cache.emplace(key, std::move(e)).first;
  }
  Entry& e = it->second;
  e.a.set_data_handle(s.a.data());
  e.b.set_data_handle(s.b.data());
  e.c.set_data_handle(c);
  e.prim.execute(s.stream, {{DNNL_ARG_SRC, e.a}, {DNNL_ARG_WEIGHTS, e.b}, {DNNL_ARG_DST, e.c}});
  s.stream.wait();
}

}  // namespace transteleop
