#pragma once
// Internal: a large array of trivially destructible values (expansion coefficients,
// per-target sums), first touched in parallel and, on Linux, backed by transparent
// huge pages where the system allows them (madvise mode). Page faults on fresh memory
// otherwise cost more than building the tree on some virtual machines.
#include <oneapi/tbb/parallel_for.h>

#include <cstdlib>
#include <memory>
#include <new>
#include <span>
#include <type_traits>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace mrf::engine::detail {

template <class T>
class Buffer {
  static_assert(std::is_trivially_destructible_v<T>);

 public:
  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { std::free(data_); }

  /// n value-initialised elements; call inside the scheduler so the first touch is
  /// spread over its threads.
  void assign(std::size_t n) {
    std::free(data_);
    data_ = nullptr;
    size_ = n;
    if (n == 0) return;
    constexpr std::size_t huge = std::size_t{2} << 20;
    const std::size_t bytes = (n * sizeof(T) + huge - 1) / huge * huge;
    data_ = static_cast<T*>(std::aligned_alloc(huge, bytes));
    if (!data_) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (bytes >= 2 * huge) madvise(data_, bytes, MADV_HUGEPAGE);  // a hint; failure is fine
#endif
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const auto& r) {
      std::uninitialized_value_construct(data_ + r.begin(), data_ + r.end());
    });
  }

  T* data() {
    return data_;
  }
  const T* data() const {
    return data_;
  }
  std::size_t size() const {
    return size_;
  }
  T& operator[](std::size_t i) {
    return data_[i];
  }
  const T& operator[](std::size_t i) const {
    return data_[i];
  }
  operator std::span<T>() {
    return {data_, size_};
  }
  operator std::span<const T>() const {
    return {data_, size_};
  }
  T* begin() {
    return data_;
  }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace mrf::engine::detail
