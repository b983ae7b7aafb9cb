// The output worker of a run: jobs in order, on their own thread, posting never waits
// for a job, and a failure stops what follows and reaches the caller.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <mrfluid/engine/serial_worker.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using mrf::engine::SerialWorker;

TEST_CASE("serial worker: jobs run in the order posted, on another thread") {
  SerialWorker w;
  std::vector<int> seen;
  std::thread::id where;
  for (int i = 0; i < 1000; ++i)
    w.post([&, i] {
      seen.push_back(i);
      where = std::this_thread::get_id();
    });
  w.drain();
  REQUIRE(seen.size() == 1000);
  for (int i = 0; i < 1000; ++i) CHECK(seen[std::size_t(i)] == i);
  CHECK(where != std::this_thread::get_id());
  CHECK(w.pending() == 0);
}

TEST_CASE("serial worker: post() does not wait for the job it queues") {
  // The job can only finish once the poster has gone on: a post() that waited for it
  // would leave the job to time out.
  SerialWorker w;
  std::promise<void> poster_went_on;
  std::atomic<bool> in_time{false};
  w.post([&, f = poster_went_on.get_future().share()] {
    in_time = f.wait_for(std::chrono::seconds(20)) == std::future_status::ready;
  });
  poster_went_on.set_value();
  w.drain();
  CHECK(in_time);
}

TEST_CASE("serial worker: a failed job stops the ones after it and reaches the caller") {
  // The first job waits until all three are posted, so that the failure cannot reach the
  // third post (that path is the next test's) and must come back from drain().
  SerialWorker w;
  std::vector<int> seen;
  std::promise<void> all_posted;
  w.post([&, f = all_posted.get_future().share()] {
    f.wait();
    seen.push_back(1);
  });
  w.post([] { throw std::runtime_error("trajectory.h5: disk full"); });
  w.post([&] { seen.push_back(3); });  // a checkpoint after the failed output: never
  all_posted.set_value();
  std::string message;
  try {
    w.drain();
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  CHECK(message == "trajectory.h5: disk full");
  CHECK(seen == std::vector<int>{1});
  w.post([&] { seen.push_back(4); });  // stopped: dropped
  w.drain();
  CHECK(seen == std::vector<int>{1});
}

TEST_CASE("serial worker: the error also comes back from the next post") {
  SerialWorker w;
  w.post([] { throw std::invalid_argument("bad frame"); });
  // The failure lands on the worker's thread some time after the post.
  bool thrown = false;
  for (int i = 0; i < 2000 && !thrown; ++i) {
    try {
      w.post([] {});
    } catch (const std::invalid_argument&) {
      thrown = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  CHECK(thrown);
}
