// run() allocates nothing of its own: every malloc-family call (C++ new goes through malloc too)
// made while a flag is up is counted, and attributed to oneDNN when a frame of its stack lies in
// libdnnl (its primitive execute builds an argument map on the heap in every call, which no
// caller can avoid); the engine's own code must make none, and oneDNN's count is printed.
// Replacing malloc is glibc's documented interposition; the sanitizer builds interpose it
// themselves, so there this test is left to the Release pass.
#include <gtest/gtest.h>

#if !defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <execinfo.h>
#include <malloc.h>

#include <cstring>

#include <atomic>
#include <cstdlib>

#include "runtime/engine.h"
#include "tests/runtime/test_models.h"

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0}, g_onednn_allocations{0};
thread_local bool t_inside = false;

bool called_from_onednn() {
  void* frames[32];
  const int n = backtrace(frames, 32);
  for (int i = 1; i < n; ++i) {
    Dl_info info;
    if (dladdr(frames[i], &info) && info.dli_fname && std::strstr(info.dli_fname, "libdnnl")) return true;
  }
  return false;
}

inline void count() {
  if (!g_counting.load(std::memory_order_relaxed) || t_inside) return;
  t_inside = true;
  (called_from_onednn() ? g_onednn_allocations : g_allocations).fetch_add(1, std::memory_order_relaxed);
  t_inside = false;
}
}  // namespace

extern "C" {
void* malloc(size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
void* aligned_alloc(size_t a, size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, size_t a, size_t n) {
  count();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
}

namespace transteleop {
namespace {

TEST(EngineAllocationTest, RunAllocatesNothingOutsideOneDnn) {
  auto g = testing_models::random_generator(testing_models::small_net(true), 21);
  const std::vector<float> x = testing_models::random_input(96, 3);
  for (ModelPrecision p : {ModelPrecision::kFp32, ModelPrecision::kBf16})
    for (int threads : {1, 2})
      for (bool emulate : {false, true}) {
        if (p == ModelPrecision::kFp32 && emulate) continue;
        InferenceEngine engine(fold_transteleop(g.net->config(), g.tensors, g.joint_map, g.info,
                                                {.precision = p}),
                               {.threads = threads, .force_bf16_emulation = emulate});
        std::vector<float> joints(22);
        // The counter itself must see allocations, or a zero below would mean nothing.
        { void* warm[4]; backtrace(warm, 4); }  // loads libgcc's unwinder before counting
        g_allocations = 0;
        g_counting = true;
        void* probe = std::malloc(64);
        g_counting = false;
        std::free(probe);
        ASSERT_EQ(g_allocations.load(), 1);
        g_allocations = 0;
        g_onednn_allocations = 0;
        g_counting = true;
        for (int frame = 0; frame < 20; ++frame) engine.run(x.data(), joints.data());
        g_counting = false;
        EXPECT_EQ(g_allocations.load(), 0)
            << precision_name(p) << " threads " << threads << (emulate ? " emulated" : "");
        std::printf("%s, %d threads%s: oneDNN made %.0f allocations a frame\n", precision_name(p), threads,
                    emulate ? ", emulated" : "", g_onednn_allocations.load() / 20.0);
      }
}

}  // namespace
}  // namespace transteleop
#endif
