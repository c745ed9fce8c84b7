// A layer's bf16 copy of its weights for the bf16 fast path: made once per forward (the weights
// change only between steps, in the optimizer) and used by every product of that forward and of
// the backward that follows, instead of re-rounding the weights in each product.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/exec_context.h"
#include "nn/kernels/gemm.h"

namespace transteleop {

// Rounds w into *out (grow-only storage, so steady-state steps do not allocate), split across
// the pool.
inline void refresh_bf16_copy(ExecContext& ctx, const Tensor& w, std::vector<uint16_t>* out) {
  if (int64_t(out->size()) < w.size()) out->resize(w.size());
  ctx.pool->parallel_for(w.size(), [&](int64_t b, int64_t e, int) {
    convert_to_bf16(w.data() + b, e - b, out->data() + b);
  }, 1 << 16);
}

}  // namespace transteleop
