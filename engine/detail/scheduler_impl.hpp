#pragma once
// Internal: the TBB arena behind a Scheduler. Included only by engine sources.
#include <oneapi/tbb/task_arena.h>

#include <mrfluid/engine/scheduler.hpp>

namespace mrf::engine {

struct Scheduler::Impl {
  explicit Impl(int threads) : arena(threads) {}
  tbb::task_arena arena;
};

}  // namespace mrf::engine
