#include <mrfluid/engine/serial_worker.hpp>

namespace mrf::engine {

SerialWorker::SerialWorker() : thread_([this] { work(); }) {}

SerialWorker::~SerialWorker() {
  {
    std::unique_lock lock(mutex_);
    idle_.wait(lock, [&] { return (jobs_.empty() && !running_) || failure_; });
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void SerialWorker::rethrow_failure() {
  if (!failure_) return;
  std::exception_ptr e = failure_;
  failure_ = nullptr;  // reported once; the worker stays stopped (jobs are dropped)
  stop_ = true;
  std::rethrow_exception(e);
}

void SerialWorker::post(std::function<void()> job) {
  {
    std::lock_guard lock(mutex_);
    rethrow_failure();
    if (stop_) return;  // stopped by a failure already reported
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

void SerialWorker::drain() {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [&] { return (jobs_.empty() && !running_) || failure_ || stop_; });
  rethrow_failure();
}

std::size_t SerialWorker::pending() const {
  std::lock_guard lock(mutex_);
  return jobs_.size() + (running_ ? 1 : 0);
}

void SerialWorker::work() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
    if (jobs_.empty()) return;  // stop_ and nothing left
    std::function<void()> job = std::move(jobs_.front());
    jobs_.pop_front();
    running_ = true;
    lock.unlock();
    std::exception_ptr error;
    try {
      job();
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    running_ = false;
    if (error) {
      failure_ = error;
      jobs_.clear();  // nothing after a failed job: it may have left its files half done
    }
    idle_.notify_all();
  }
}

}  // namespace mrf::engine
