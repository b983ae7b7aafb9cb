#pragma once
// A reusable dependency graph of named tasks, run on a Scheduler (oneTBB flow graph).
//
// Tasks are added in a sequential program order with the data blocks they read and
// write; edges are derived from those declarations (sequential task flow, as StarPU
// and TBFMM do): a task runs after the last writer of every block it touches, and a
// writer after the readers since the last write. Any correct sequential order thus
// gives a correct parallel one. The graph is built once and run many times.
// Every task has a name and a pass; the graph dumps as DOT and records a Chrome
// trace-event file (open it in Perfetto) of which task ran on which thread when.
//
//   mrf::engine::TaskGraph g(sched);
//   auto a = g.block("x", 0);
//   g.add("fill", "init", 0, {}, {a}, [&] { ... });
//   g.add("use", "work", 0, {a}, {}, [&] { ... });
//   g.run();
#include <cstdint>
#include <functional>
#include <memory>
#include <mrfluid/engine/scheduler.hpp>
#include <string>
#include <vector>

namespace mrf::engine {

/// A data block: a kind (a short name such as "multipole") and an index.
struct Block {
  std::uint32_t kind = 0;
  std::uint64_t index = 0;
  bool operator==(const Block&) const = default;
};

/// Seconds spent in each pass during the last run, summed over its tasks.
struct PassTime {
  std::string pass;
  double seconds = 0;
  std::size_t tasks = 0;
};

class TaskGraph {
 public:
  explicit TaskGraph(std::shared_ptr<Scheduler> scheduler);
  ~TaskGraph();
  TaskGraph(const TaskGraph&) = delete;
  TaskGraph& operator=(const TaskGraph&) = delete;

  /// The block `index` of the kind named `kind` (kinds are registered on first use).
  Block block(const std::string& kind, std::uint64_t index);

  /// Adds a task after all tasks added before it; higher priority runs first when
  /// several tasks are ready. Returns the task's id. Adding to a graph that has run
  /// rebuilds its flow graph at the next run.
  int add(std::string name, std::string pass, int priority, const std::vector<Block>& reads,
          const std::vector<Block>& writes, std::function<void()> body);

  /// Builds the flow graph now rather than at the first run() (it is reused after).
  void prepare();

  /// Runs every task once; rethrows the first exception a task threw.
  void run();

  std::size_t size() const;
  std::size_t edges() const;
  const std::vector<int>& predecessors(int task) const;
  const std::string& name(int task) const;

  /// Graphviz DOT of tasks (coloured by pass) and their dependencies.
  std::string dot() const;

  /// Records per-task start/end times and threads from now on (Chrome trace-event JSON).
  void set_tracing(bool on);
  std::string trace_json() const;
  void clear_trace();

  std::vector<PassTime> pass_times() const;
  std::shared_ptr<Scheduler> scheduler() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mrf::engine
