#pragma once
// Jobs run one at a time, in the order posted, on a thread of their own: what must keep
// its order but must not hold up the solver, such as a run's output (observables,
// trajectory frames, checkpoints; app/run_loop.cpp). post() returns at once; the
// solver goes on while the job writes.
//
// A job that throws stops the worker: the jobs after it are dropped, so what was written
// before it stays consistent (a checkpoint never follows output that failed), and the
// next post() or drain() rethrows the exception in the caller's thread.
//
//   mrf::engine::SerialWorker out;
//   out.post([frame = copy_of_state()] { write(frame); });
//   ...
//   out.drain();  // everything written, or the first failure rethrown
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace mrf::engine {

class SerialWorker {
 public:
  SerialWorker();
  /// Finishes the jobs posted; an error nobody collected is dropped (call drain()).
  ~SerialWorker();
  SerialWorker(const SerialWorker&) = delete;
  SerialWorker& operator=(const SerialWorker&) = delete;

  /// Queues `job`; rethrows the error of an earlier job instead if one failed.
  void post(std::function<void()> job);
  /// Waits until every job posted has run; rethrows the first failure.
  void drain();
  /// Jobs posted and not finished.
  std::size_t pending() const;

 private:
  void work();
  void rethrow_failure();  // with the lock held

  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_;
  std::deque<std::function<void()>> jobs_;
  bool running_ = false, stop_ = false;
  std::exception_ptr failure_;
  std::thread thread_;  // last: started when the rest is ready
};

}  // namespace mrf::engine
