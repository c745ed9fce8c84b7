// A small dense tensor: contiguous row-major storage, up to 4 dimensions (NCHW for images,
// (N, F) for features). Storage only grows, so resizing to a shape seen before does not allocate:
// a steady-state training step reuses every buffer of the step before.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <initializer_list>
#include <new>
#include <ostream>
#include <vector>

#include "core/error.h"

namespace transteleop {

struct Shape {
  std::array<int, 4> dims{0, 0, 0, 0};
  int rank = 0;

  Shape() = default;
  Shape(std::initializer_list<int> d) {
    TT_CHECK(d.size() <= 4, "tensor rank ", d.size(), " > 4");
    for (int v : d) dims[rank++] = v;
  }
  int operator[](int i) const { return dims[i]; }
  int64_t numel() const {
    int64_t n = 1;
    for (int i = 0; i < rank; ++i) n *= dims[i];
    return rank == 0 ? 0 : n;
  }
  bool operator==(const Shape& o) const {
    if (rank != o.rank) return false;
    for (int i = 0; i < rank; ++i)
      if (dims[i] != o.dims[i]) return false;
    return true;
  }
  bool operator!=(const Shape& o) const { return !(*this == o); }
};

inline std::ostream& operator<<(std::ostream& os, const Shape& s) {
  os << "(";
  for (int i = 0; i < s.rank; ++i) os << (i ? ", " : "") << s.dims[i];
  return os << ")";
}

// Tensor storage on 64-byte boundaries (a cache line; glibc's malloc gives 16), so that vector
// loops over a tensor's rows start on a line and the non-temporal stores of the kernels that
// stream a tensor out (they need 32-byte alignment) can be used.
template <typename T>
struct TensorAllocator {
  using value_type = T;
  static constexpr size_t kAlign = 64;
  TensorAllocator() = default;
  template <typename U>
  TensorAllocator(const TensorAllocator<U>&) {}
  T* allocate(size_t n) {
    if (n > (size_t(1) << 40) / sizeof(T)) throw std::bad_array_new_length();  // 1 TiB: a size bug
    void* p = std::aligned_alloc(kAlign, (n * sizeof(T) + kAlign - 1) / kAlign * kAlign);
    if (!p) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t) { std::free(p); }
  template <typename U>
  bool operator==(const TensorAllocator<U>&) const { return true; }
  template <typename U>
  bool operator!=(const TensorAllocator<U>&) const { return false; }
};

template <typename T>
class TensorT {
 public:
  using Scalar = T;
  TensorT() = default;
  explicit TensorT(const Shape& shape) { resize(shape); }

  // Sets the shape; reallocates only when the new size exceeds the capacity held so far.
  // Contents are unspecified after a resize that changes the size (callers overwrite them).
  void resize(const Shape& shape) {
    shape_ = shape;
    const int64_t n = shape.numel();
    if (static_cast<int64_t>(storage_.size()) < n) storage_.resize(n);
  }
  // Same as resize but the values are zero.
  void resize_zero(const Shape& shape) {
    resize(shape);
    zero();
  }

  const Shape& shape() const { return shape_; }
  int rank() const { return shape_.rank; }
  int dim(int i) const { return shape_.dims[i]; }
  int64_t size() const { return shape_.numel(); }

  T* data() { return storage_.data(); }
  const T* data() const { return storage_.data(); }
  T& operator[](int64_t i) { return storage_[i]; }
  const T& operator[](int64_t i) const { return storage_[i]; }

  void zero() { fill(T(0)); }
  void fill(T v) { std::fill(storage_.begin(), storage_.begin() + size(), v); }
  // Copies shape and values (storage grows only if needed).
  void copy_from(const TensorT& o) {
    resize(o.shape());
    std::copy(o.data(), o.data() + o.size(), data());
  }
  // Reinterprets the same values under another shape of equal size.
  void reshape(const Shape& shape) {
    TT_CHECK(shape.numel() == size(), "reshape ", shape_, " -> ", shape, " changes the size");
    shape_ = shape;
  }

 private:
  Shape shape_;
  std::vector<T, TensorAllocator<T>> storage_;
};

using Tensor = TensorT<float>;

// Converts between precisions (tests run the layers in double).
template <typename To, typename From>
TensorT<To> tensor_cast(const TensorT<From>& x) {
  TensorT<To> y(x.shape());
  for (int64_t i = 0; i < x.size(); ++i) y[i] = static_cast<To>(x[i]);
  return y;
}

}  // namespace transteleop
