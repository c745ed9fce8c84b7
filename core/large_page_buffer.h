// An array on 2 MiB-aligned memory that asks the kernel for transparent huge pages
// (madvise(MADV_HUGEPAGE), which machines whose THP setting is `madvise` need) before it is first
// touched. The engine keeps the weights it streams every frame in these: fewer TLB misses and
// longer hardware-prefetch runs (docs/performance.md). Where the kernel refuses, it is ordinary
// memory.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdlib>
#include <new>
#include <utility>

namespace transteleop {

template <typename T>
class LargePageBuffer {
 public:
  static constexpr size_t kPage = size_t(2) << 20;

  LargePageBuffer() = default;
  explicit LargePageBuffer(size_t n) : n_(n) {
    if (n == 0) return;
    const size_t bytes = (n * sizeof(T) + kPage - 1) / kPage * kPage;
    data_ = static_cast<T*>(std::aligned_alloc(kPage, bytes));
    if (!data_) throw std::bad_alloc();
    (void)madvise(data_, bytes, MADV_HUGEPAGE);
  }
  ~LargePageBuffer() { std::free(data_); }
  LargePageBuffer(LargePageBuffer&& o) noexcept
      : data_(std::exchange(o.data_, nullptr)), n_(std::exchange(o.n_, 0)) {}
  LargePageBuffer& operator=(LargePageBuffer&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(n_, o.n_);
    return *this;
  }
  LargePageBuffer(const LargePageBuffer&) = delete;
  LargePageBuffer& operator=(const LargePageBuffer&) = delete;

  T* data() { return data_; }
  const T* data() const { return data_; }
  size_t size() const { return n_; }

 private:
  T* data_ = nullptr;
  size_t n_ = 0;
};

}  // namespace transteleop
