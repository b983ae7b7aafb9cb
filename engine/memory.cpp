#include <cstdlib>  // defines __GLIBC__ where it is glibc
#include <mrfluid/engine/memory.hpp>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mrf::engine {

void keep_freed_memory() {
#if defined(__GLIBC__)
  // Blocks up to 32 MiB (glibc's largest mmap threshold on 64-bit) come from the heap,
  // and the heap is not trimmed below 1 GiB of free memory at its top.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace mrf::engine
