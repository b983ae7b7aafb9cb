// The task graph apart from any physics: edges derived from declared accesses, reuse
// across runs, exceptions, the DOT dump and the Chrome trace.
#include <doctest/doctest.h>

#include <atomic>
#include <mrfluid/engine/task_graph.hpp>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

using mrf::engine::Scheduler;
using mrf::engine::TaskGraph;

TEST_CASE("task graph: edges follow read-after-write, write-after-write, write-after-read") {
  TaskGraph g(std::make_shared<Scheduler>(2));
  const auto A = g.block("a", 0), B = g.block("b", 0);
  const int w1 = g.add("w1", "x", 0, {}, {A}, [] {});
  const int r1 = g.add("r1", "x", 0, {A}, {}, [] {});
  const int r2 = g.add("r2", "x", 0, {A}, {B}, [] {});
  const int w2 = g.add("w2", "x", 0, {}, {A}, [] {});
  const int w3 = g.add("w3", "x", 0, {}, {A}, [] {});
  const int free = g.add("free", "y", 0, {}, {g.block("c", 7)}, [] {});
  CHECK(g.predecessors(w1).empty());
  CHECK(g.predecessors(r1) == std::vector<int>{w1});
  CHECK(g.predecessors(r2) == std::vector<int>{w1});
  CHECK(g.predecessors(w2) == std::vector<int>{w1, r1, r2});  // WAW + WAR
  CHECK(g.predecessors(w3) == std::vector<int>{w2});
  CHECK(g.predecessors(free).empty());
  CHECK(g.block("a", 0) == A);
  CHECK_FALSE(g.block("b", 0) == A);
}

TEST_CASE("task graph: a chain and a fan run in dependency order, many times") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    TaskGraph g(std::make_shared<Scheduler>(threads));
    std::mutex m;
    std::vector<int> order;
    auto log = [&](int i) {
      std::lock_guard lock(m);
      order.push_back(i);
    };
    const auto X = g.block("x", 0);
    std::vector<mrf::engine::Block> leaves;
    g.add("root", "p", 0, {}, {X}, [&] { log(0); });
    for (int i = 1; i <= 8; ++i) {
      leaves.push_back(g.block("leaf", i));
      g.add("fan", "p", i % 3, {X}, {leaves.back()}, [&, i] { log(i); });
    }
    g.add("join", "p", 0, leaves, {}, [&] { log(99); });
    for (int run = 0; run < 20; ++run) {
      order.clear();
      g.run();
      REQUIRE(order.size() == 10);
      CHECK(order.front() == 0);
      CHECK(order.back() == 99);
    }
    CHECK(g.size() == 10);
    CHECK(g.edges() == 16);
    // A task added after runs is part of the next run, after the join.
    int late = 0;
    g.add("late", "p", 0, {}, {g.block("leaf", 1)}, [&] { late = order.back(); });
    order.clear();
    g.run();
    CHECK(late == 99);
  }
}

TEST_CASE("task graph: independent tasks overlap on two threads") {
  // Each task waits until the other has started: only possible if they run at the same
  // time. (A time limit instead of a sleep keeps this robust on a loaded machine.)
  TaskGraph g(std::make_shared<Scheduler>(2));
  std::atomic<int> started{0};
  std::atomic<bool> met[2] = {false, false};
  for (int i = 0; i < 2; ++i)
    g.add("meet", "p", 0, {}, {g.block("own", i)}, [&, i] {
      ++started;
      const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(20);
      while (started.load() < 2 && std::chrono::steady_clock::now() < limit)
        std::this_thread::yield();
      met[i] = started.load() == 2;
    });
  g.run();
  CHECK(met[0].load());
  CHECK(met[1].load());
}

TEST_CASE("task graph: an exception reaches run() and the graph stays usable") {
  TaskGraph g(std::make_shared<Scheduler>(2));
  bool fail = true;
  int after = 0;
  const auto A = g.block("a", 0);
  g.add("maybe fail", "p", 0, {}, {A}, [&] {
    if (fail) throw std::runtime_error("boom");
  });
  g.add("after", "p", 0, {A}, {}, [&] { ++after; });
  CHECK_THROWS_WITH(g.run(), "boom");
  fail = false;
  g.run();
  CHECK(after == 1);
}

TEST_CASE("task graph: DOT dump and Chrome trace") {
  TaskGraph g(std::make_shared<Scheduler>(2));
  const auto A = g.block("a", 0);
  g.add("first \"one\"", "p1", 0, {}, {A}, [] {});
  g.add("second", "p2", 0, {A}, {}, [] {});
  const std::string dot = g.dot();
  CHECK(dot.find("digraph") != std::string::npos);
  CHECK(dot.find("t0 -> t1") != std::string::npos);
  CHECK(dot.find("first \\\"one\\\"") != std::string::npos);

  g.set_tracing(true);
  g.run();
  const auto j = nlohmann::json::parse(g.trace_json());
  REQUIRE(j["traceEvents"].size() == 2);
  double end_first = 0, start_second = 0;
  for (const auto& e : j["traceEvents"]) {
    CHECK(e["ph"] == "X");
    CHECK(e["tid"].get<int>() >= 0);
    if (e["name"] == "second")
      start_second = e["ts"].get<double>();
    else
      end_first = e["ts"].get<double>() + e["dur"].get<double>();
  }
  CHECK(start_second >= end_first);
  const auto pt = g.pass_times();
  REQUIRE(pt.size() == 2);
  CHECK(pt[0].pass == "p1");
  CHECK(pt[0].tasks == 1);
}
