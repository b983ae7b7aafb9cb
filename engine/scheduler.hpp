#pragma once
// The pool of worker threads that mrfluid's task graphs run on: a fixed number of
// threads, isolated from the host program's own TBB work. Several engines (an FMM,
// a solver, a whole simulation) can share one scheduler so that their tasks
// interleave on the same cores.
//
//   auto sched = std::make_shared<mrf::engine::Scheduler>(2);
//   sched->execute([&] { /* parallel work runs on 2 threads */ });
#include <functional>
#include <memory>

namespace mrf::engine {

class Scheduler {
 public:
  /// threads <= 0: all cores the process may use.
  explicit Scheduler(int threads = 0);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  int threads() const;
  /// Runs fn inside the scheduler's threads; parallel algorithms and task graphs
  /// started from fn use exactly this pool. Exceptions propagate to the caller.
  void execute(const std::function<void()>& fn);

  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrf::engine
