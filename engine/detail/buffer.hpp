#pragma once
// Internal: a large array of trivially destructible values (expansion coefficients,
// per-target sums), first touched in parallel and, on Linux, backed by transparent
// huge pages where the system allows them (madvise mode). Page faults on fresh memory
// otherwise cost more than building the tree on some virtual machines.
//
// A time stepper builds an FMM plan, and so these arrays, for every solve or step; the
// blocks of freed buffers are kept in a process-wide pool (up to `pool_bytes`) and
// handed to the next buffer that fits, so that a plan's arrays cost neither the
// allocator's mmap and munmap nor the page faults of fresh memory (7 % of the seed's
// 5 % case, perf/RESULTS.md).
#include <oneapi/tbb/parallel_for.h>

#include <cstddef>
#include <memory>
#include <span>
#include <type_traits>

namespace mrf::engine::detail {

/// Memory the pool may keep for later buffers.
inline constexpr std::size_t pool_bytes = std::size_t{256} << 20;

/// A block of at least `bytes` (a multiple of 2 MiB), 2 MiB aligned: a pooled one that
/// fits (at most twice the size asked, so that small buffers do not hold large blocks),
/// else a new one; `bytes` is set to the block's size. Thread-safe.
void* take_block(std::size_t& bytes);
/// Returns a block of take_block() to the pool, or frees it if the pool is full.
void give_block(void* block, std::size_t bytes) noexcept;

template <class T>
class Buffer {
  static_assert(std::is_trivially_destructible_v<T>);

 public:
  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  ~Buffer() { release(); }

  /// n value-initialised elements; call inside the scheduler so the first touch is
  /// spread over its threads.
  void assign(std::size_t n) {
    release();
    size_ = n;
    if (n == 0) return;
    constexpr std::size_t huge = std::size_t{2} << 20;
    bytes_ = (n * sizeof(T) + huge - 1) / huge * huge;
    data_ = static_cast<T*>(take_block(bytes_));
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 15), [&](const auto& r) {
      std::uninitialized_value_construct(data_ + r.begin(), data_ + r.end());
    });
  }

  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  operator std::span<T>() { return {data_, size_}; }
  operator std::span<const T>() const { return {data_, size_}; }
  T* begin() { return data_; }

 private:
  void release() noexcept {
    if (data_) give_block(data_, bytes_);
    data_ = nullptr;
    size_ = bytes_ = 0;
  }

  T* data_ = nullptr;
  std::size_t size_ = 0, bytes_ = 0;
};

}  // namespace mrf::engine::detail
