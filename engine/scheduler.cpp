#include <oneapi/tbb/info.h>

#include <mrfluid/engine/detail/scheduler_impl.hpp>

namespace mrf::engine {

Scheduler::Scheduler(int threads)
    : impl_(std::make_unique<Impl>(threads > 0 ? threads : tbb::info::default_concurrency())) {}

Scheduler::~Scheduler() = default;

int Scheduler::threads() const {
  return impl_->arena.max_concurrency();
}

void Scheduler::execute(const std::function<void()>& fn) {
  impl_->arena.execute(fn);
}

}  // namespace mrf::engine
