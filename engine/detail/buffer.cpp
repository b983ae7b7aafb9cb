#include <algorithm>
#include <cstdlib>
#include <mrfluid/engine/detail/buffer.hpp>
#include <mutex>
#include <new>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace mrf::engine::detail {
namespace {

constexpr std::size_t huge = std::size_t{2} << 20;

struct Pool {
  std::mutex mutex;
  std::vector<std::pair<void*, std::size_t>> blocks;  // block, bytes
  std::size_t bytes = 0;
};

// Never destroyed: a buffer in a static object may be released after every other
// static is gone. The pooled blocks stay reachable through it, and the system takes
// them back at exit.
Pool& pool() {
  static Pool* p = new Pool;
  return *p;
}

}  // namespace

void* take_block(std::size_t& bytes) {
  {
    Pool& p = pool();
    const std::lock_guard lock(p.mutex);
    auto best = p.blocks.end();
    for (auto it = p.blocks.begin(); it != p.blocks.end(); ++it)
      if (it->second >= bytes && it->second <= 2 * bytes &&
          (best == p.blocks.end() || it->second < best->second))
        best = it;
    if (best != p.blocks.end()) {
      void* block = best->first;
      bytes = best->second;
      p.bytes -= bytes;
      *best = p.blocks.back();
      p.blocks.pop_back();
      return block;
    }
  }
  void* block = std::aligned_alloc(huge, bytes);
  if (!block) throw std::bad_alloc();
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes >= 2 * huge) madvise(block, bytes, MADV_HUGEPAGE);  // a hint; failure is fine
#endif
  return block;
}

void give_block(void* block, std::size_t bytes) noexcept {
  Pool& p = pool();
  {
    const std::lock_guard lock(p.mutex);
    if (p.bytes + bytes <= pool_bytes) {
      try {
        p.blocks.emplace_back(block, bytes);
        p.bytes += bytes;
        return;
      } catch (...) {  // no room to record it: free it below
      }
    }
  }
  std::free(block);
}

}  // namespace mrf::engine::detail
