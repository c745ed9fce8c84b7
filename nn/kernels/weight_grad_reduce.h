// Per-thread partial weight/bias gradients for layers whose backward splits the batch across
// threads: thread t accumulates into its own zeroed buffer, then the parts are added into the
// layer's gradient in thread order (a fixed order, so the result is deterministic).
#pragma once

#include <array>
#include <cstdint>

#include "nn/exec_context.h"

namespace transteleop {

class WeightGradReduce {
 public:
  // Uses scratch slots 2 (weights) and 3 (bias) of every thread. The weight parts are not
  // zeroed: a thread's first product writes its part (beta_for(t) is 0 the first time, 1 after),
  // which saves a memset of threads x weight_size floats per layer and step.
  WeightGradReduce(ExecContext& ctx, int64_t weight_size, int64_t bias_size)
      : ctx_(ctx), weight_size_(weight_size), bias_size_(bias_size) {
    TT_CHECK(ctx.pool->num_threads() <= kMaxThreads, "WeightGradReduce supports up to ",
             kMaxThreads, " threads, the pool has ", ctx.pool->num_threads());
    for (int t = 0; t < ctx.pool->num_threads(); ++t) {
      ctx.scratch(t, 2).resize({int(weight_size)});
      if (bias_size) ctx.scratch(t, 3).resize_zero({int(bias_size)});
    }
  }
  float* weight_part(int t) { return ctx_.scratch(t, 2).data(); }
  float* bias_part(int t) { return bias_size_ ? ctx_.scratch(t, 3).data() : nullptr; }
  // The GEMM beta for thread t's next product into its weight part: 0 (overwrite) the first time.
  float beta_for(int t) {
    const float beta = written_[t] ? 1.f : 0.f;
    written_[t] = true;
    return beta;
  }

  void add_into(Tensor* dW, Tensor* db) {
    const int threads = ctx_.pool->num_threads();
    ctx_.pool->parallel_for(weight_size_, [&](int64_t b, int64_t e, int) {
      for (int t = 0; t < threads; ++t) {
        if (!written_[t]) continue;  // the thread got no images
        const float* part = ctx_.scratch(t, 2).data();
        for (int64_t i = b; i < e; ++i) (*dW)[i] += part[i];
      }
    }, 4096);
    if (db) add_bias_into(db);
  }

  void add_bias_into(Tensor* db) {
    for (int t = 0; t < ctx_.pool->num_threads(); ++t) {
      const float* part = ctx_.scratch(t, 3).data();
      for (int64_t i = 0; i < bias_size_; ++i) (*db)[i] += part[i];
    }
  }
  static constexpr int kMaxThreads = 64;

 private:
  ExecContext& ctx_;
  int64_t weight_size_, bias_size_;
  std::array<bool, kMaxThreads> written_{};  // whether thread t's weight part holds values
};

}  // namespace transteleop
