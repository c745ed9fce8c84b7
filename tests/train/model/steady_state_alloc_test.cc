// A steady-state training step allocates nothing in our code: every tensor, cache and scratch
// buffer reaches its size in the first step and is reused. Counted through the replaceable
// global operator new (which std::vector and friends use). oneDNN's own allocations are counted
// apart: its malloc'ed packing buffers never reach operator new, and dnnl_primitive_execute builds
// its argument map with operator new on every call (about 6 per call; nothing on our side avoids
// it), so a call whose immediate caller lies in libdnnl is counted in g_onednn_news instead.
#include <gtest/gtest.h>

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <new>

#include "nn/net/transteleop_net.h"
#include "train/losses/transteleop_loss.h"
#include "train/optim/adam.h"

namespace {
std::atomic<long> g_news{0};         // test-only instrumentation of the global allocator
std::atomic<long> g_onednn_news{0};  // the same, for calls made from inside libdnnl
}

// AddressSanitizer owns operator new/delete itself; under it the count is not taken and the test
// skips (the Release run of the suite checks it).
#if !defined(__SANITIZE_ADDRESS__)
#define TT_COUNT_ALLOCATIONS 1
static bool called_from_onednn(void* return_address) {
  Dl_info info;
  return dladdr(return_address, &info) && info.dli_fname && std::strstr(info.dli_fname, "libdnnl");
}
void* operator new(std::size_t n) {
  if (called_from_onednn(__builtin_return_address(0))) ++g_onednn_news;
  else ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#endif

namespace transteleop {
namespace {

TEST(SteadyStateTest, TrainStepDoesNotAllocateAfterTheFirst) {
#if !defined(TT_COUNT_ALLOCATIONS)
  GTEST_SKIP() << "AddressSanitizer replaces operator new; allocations are counted in the Release build";
#endif
  TransteleopConfig cfg;
  TransteleopNet net(cfg);
  Rng rng(1);
  net.init(&rng);
  ThreadPool pool(2);
  ExecContext ctx(&pool);
  Adam adam(net.params(), AdamOptions{});
  const int N = 2;
  Tensor x({N, 1, 96, 96}), target({N, 1, 96, 96}), alpha({N, 1, 96, 96}), tj({N, 22});
  for (int64_t i = 0; i < x.size(); ++i) {
    x[i] = float(rng.uniform(-1, 1));
    target[i] = float(rng.uniform(-1, 1));
    alpha[i] = float(rng.uniform(0, 1));
  }
  tj.fill(0.5f);
  Tensor d_image, d_joints;
  auto params = net.params();
  auto step = [&] {
    for (auto& p : params) p.grad->zero();
    auto out = net.forward(ctx, x, &rng);
    hand_loss({}, *out.image, *out.joints, target, alpha, tj, &d_image, &d_joints);
    net.backward(ctx, d_image, d_joints);
    adam.step(pool);
  };
  step();
  step();
  const long before = g_news.load(), onednn_before = g_onednn_news.load();
  step();
  EXPECT_EQ(g_news.load() - before, 0) << "allocations in a steady-state step";
  std::printf("oneDNN's own operator new calls in the step: %ld\n", g_onednn_news.load() - onednn_before);
  EXPECT_GT(before, 0);  // the counter works
}

}  // namespace
}  // namespace transteleop
