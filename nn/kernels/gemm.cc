#include "nn/kernels/gemm.h"

#include <dnnl.h>

#include "core/error.h"

extern "C" void omp_set_num_threads(int);  // libgomp, which libdnnl is built against

namespace transteleop {

template <typename T>
void gemm_reference(const GemmArgs& g, const T* a, const T* b, T* c) {
  for (int64_t i = 0; i < g.m; ++i) {
    for (int64_t j = 0; j < g.n; ++j) {
      T sum = 0;
      for (int64_t p = 0; p < g.k; ++p) {
        const T av = g.trans_a ? a[p * g.lda + i] : a[i * g.lda + p];
        const T bv = g.trans_b ? b[j * g.ldb + p] : b[p * g.ldb + j];
        sum += av * bv;
      }
      T& out = c[i * g.ldc + j];
      out = static_cast<T>(g.alpha) * sum + (g.beta == 0.f ? T(0) : static_cast<T>(g.beta) * out);
    }
  }
}
template void gemm_reference<float>(const GemmArgs&, const float*, const float*, float*);
template void gemm_reference<double>(const GemmArgs&, const double*, const double*, double*);

void gemm_fast(const GemmArgs& g, const float* a, const float* b, float* c) {
  if (g.m == 0 || g.n == 0) return;
  // oneDNN parallelises each call with OpenMP; our own pool already splits the work, so the
  // calling thread asks OpenMP for one thread (a per-thread setting, a store; set on every call
  // rather than remembered per thread).
  omp_set_num_threads(1);
  const dnnl_status_t st =
      dnnl_sgemm(g.trans_a ? 'T' : 'N', g.trans_b ? 'T' : 'N', g.m, g.n, g.k, g.alpha, a, g.lda,
                 b, g.ldb, g.beta, c, g.ldc);
  TT_CHECK(st == dnnl_success, "dnnl_sgemm failed with status ", static_cast<int>(st), " for m=",
           g.m, " n=", g.n, " k=", g.k);
}

}  // namespace transteleop
