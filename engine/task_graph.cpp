#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <mrfluid/engine/detail/scheduler_impl.hpp>
#include <mrfluid/engine/task_graph.hpp>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace mrf::engine {
namespace {

using clock = std::chrono::steady_clock;

struct Task {
  std::string name, pass;
  int priority = 0;
  std::function<void()> body;
  std::vector<int> preds;
  double last_seconds = 0;
};

struct Event {
  int task;
  double t0, t1;  // microseconds since trace start
};

struct BlockState {
  int last_writer = -1;
  std::vector<int> readers;  // since the last write
};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

struct TaskGraph::Impl {
  std::shared_ptr<Scheduler> scheduler;
  std::vector<Task> tasks;
  std::map<std::string, std::uint32_t> kinds;
  std::vector<std::vector<BlockState>> blocks;  // [kind][index]

  BlockState& state(const Block& b) {
    if (b.kind >= blocks.size()) blocks.resize(b.kind + 1);
    auto& v = blocks[b.kind];
    if (b.index >= v.size()) v.resize(std::max<std::size_t>(b.index + 1, 2 * v.size()));
    return v[b.index];
  }
  std::unique_ptr<tbb::flow::graph> graph;
  std::unique_ptr<tbb::flow::broadcast_node<tbb::flow::continue_msg>> start;
  std::vector<std::unique_ptr<tbb::flow::continue_node<tbb::flow::continue_msg>>> nodes;
  std::size_t n_edges = 0;

  bool tracing = false;
  clock::time_point trace_start = clock::now();
  std::vector<std::vector<Event>> events;  // per arena slot
  std::mutex error_mutex;

  void teardown() {
    if (!graph) return;
    scheduler->execute([&] {
      nodes.clear();
      start.reset();
      graph.reset();
    });
  }

  void build() {
    graph = std::make_unique<tbb::flow::graph>();
    start = std::make_unique<tbb::flow::broadcast_node<tbb::flow::continue_msg>>(*graph);
    nodes.reserve(tasks.size());
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const int id = static_cast<int>(i);
      const auto prio = static_cast<tbb::flow::node_priority_t>(std::max(0, tasks[i].priority));
      nodes.push_back(std::make_unique<tbb::flow::continue_node<tbb::flow::continue_msg>>(
          *graph, [this, id](const tbb::flow::continue_msg&) { execute(id); }, prio));
    }
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      if (tasks[i].preds.empty())
        tbb::flow::make_edge(*start, *nodes[i]);
      else
        for (int p : tasks[i].preds) tbb::flow::make_edge(*nodes[p], *nodes[i]);
    }
  }

  void execute(int id) {
    const auto t0 = clock::now();
    tasks[id].body();
    const auto t1 = clock::now();
    tasks[id].last_seconds = std::chrono::duration<double>(t1 - t0).count();
    if (tracing) {
      const int slot = tbb::this_task_arena::current_thread_index();
      if (slot >= 0 && static_cast<std::size_t>(slot) < events.size()) {
        auto us = [&](clock::time_point t) {
          return std::chrono::duration<double, std::micro>(t - trace_start).count();
        };
        events[slot].push_back({id, us(t0), us(t1)});
      }
    }
  }
};

TaskGraph::TaskGraph(std::shared_ptr<Scheduler> scheduler) : impl_(std::make_unique<Impl>()) {
  if (!scheduler) throw std::invalid_argument("TaskGraph: null scheduler");
  impl_->scheduler = std::move(scheduler);
  impl_->events.resize(impl_->scheduler->threads());
}

// The flow graph must be destroyed inside the arena it was built in.
TaskGraph::~TaskGraph() {
  impl_->teardown();
}

void TaskGraph::prepare() {
  impl_->scheduler->execute([&] {
    if (!impl_->graph) impl_->build();
  });
}

Block TaskGraph::block(const std::string& kind, std::uint64_t index) {
  auto [it, inserted] =
      impl_->kinds.try_emplace(kind, static_cast<std::uint32_t>(impl_->kinds.size()));
  return Block{it->second, index};
}

int TaskGraph::add(std::string name, std::string pass, int priority,
                   const std::vector<Block>& reads, const std::vector<Block>& writes,
                   std::function<void()> body) {
  impl_->teardown();  // the flow graph is rebuilt at the next prepare() or run()
  const int id = static_cast<int>(impl_->tasks.size());
  Task t{std::move(name), std::move(pass), priority, std::move(body), {}, 0.0};
  for (const Block& b : reads) {
    BlockState& s = impl_->state(b);
    if (s.last_writer >= 0) t.preds.push_back(s.last_writer);
  }
  for (const Block& b : writes) {
    BlockState& s = impl_->state(b);
    if (s.last_writer >= 0) t.preds.push_back(s.last_writer);
    for (int r : s.readers)
      if (r != id) t.preds.push_back(r);
  }
  // Update the block states after collecting, so a task reading and writing the same
  // block does not depend on itself.
  for (const Block& b : reads) impl_->state(b).readers.push_back(id);
  for (const Block& b : writes) {
    BlockState& s = impl_->state(b);
    s.last_writer = id;
    s.readers.clear();
  }
  std::sort(t.preds.begin(), t.preds.end());
  t.preds.erase(std::unique(t.preds.begin(), t.preds.end()), t.preds.end());
  impl_->n_edges += t.preds.size();
  impl_->tasks.push_back(std::move(t));
  return id;
}

void TaskGraph::run() {
  Impl& m = *impl_;
  m.scheduler->execute([&] {
    if (!m.graph) m.build();
    m.start->try_put(tbb::flow::continue_msg());
    try {
      m.graph->wait_for_all();
    } catch (...) {
      m.graph->reset();  // leave the graph reusable after a failed run
      throw;
    }
  });
}

std::size_t TaskGraph::size() const {
  return impl_->tasks.size();
}
std::size_t TaskGraph::edges() const {
  return impl_->n_edges;
}
const std::vector<int>& TaskGraph::predecessors(int task) const {
  return impl_->tasks.at(task).preds;
}
const std::string& TaskGraph::name(int task) const {
  return impl_->tasks.at(task).name;
}

std::string TaskGraph::dot() const {
  static const char* palette[] = {"#8dd3c7", "#ffffb3", "#bebada", "#fb8072", "#80b1d3",
                                  "#fdb462", "#b3de69", "#fccde5", "#d9d9d9", "#bc80bd"};
  std::map<std::string, int> colour;
  std::ostringstream os;
  os << "digraph mrfluid {\n  node [shape=box, style=filled, fontname=\"monospace\"];\n";
  for (std::size_t i = 0; i < impl_->tasks.size(); ++i) {
    const Task& t = impl_->tasks[i];
    const int c = colour.try_emplace(t.pass, static_cast<int>(colour.size())).first->second;
    os << "  t" << i << " [label=\"" << escape(t.name) << "\", fillcolor=\"" << palette[c % 10]
       << "\"];\n";
  }
  for (std::size_t i = 0; i < impl_->tasks.size(); ++i)
    for (int p : impl_->tasks[i].preds) os << "  t" << p << " -> t" << i << ";\n";
  os << "}\n";
  return os.str();
}

void TaskGraph::set_tracing(bool on) {
  impl_->tracing = on;
}

void TaskGraph::clear_trace() {
  for (auto& e : impl_->events) e.clear();
  impl_->trace_start = clock::now();
}

std::string TaskGraph::trace_json() const {
  std::ostringstream os;
  os << "{\"displayTimeUnit\":\"ms\",\"traceEvents\":[";
  bool first = true;
  char buf[64];
  for (std::size_t slot = 0; slot < impl_->events.size(); ++slot) {
    for (const Event& e : impl_->events[slot]) {
      const Task& t = impl_->tasks[e.task];
      os << (first ? "" : ",") << "\n{\"name\":\"" << escape(t.name) << "\",\"cat\":\""
         << escape(t.pass) << "\",\"ph\":\"X\",\"pid\":1,\"tid\":" << slot;
      std::snprintf(buf, sizeof buf, ",\"ts\":%.3f,\"dur\":%.3f}", e.t0, e.t1 - e.t0);
      os << buf;
      first = false;
    }
  }
  os << "\n]}\n";
  return os.str();
}

std::vector<PassTime> TaskGraph::pass_times() const {
  std::vector<PassTime> out;
  std::map<std::string, std::size_t> at;
  for (const Task& t : impl_->tasks) {
    auto [it, inserted] = at.try_emplace(t.pass, out.size());
    if (inserted) out.push_back({t.pass, 0.0, 0});
    out[it->second].seconds += t.last_seconds;
    out[it->second].tasks += 1;
  }
  return out;
}

std::shared_ptr<Scheduler> TaskGraph::scheduler() const {
  return impl_->scheduler;
}

}  // namespace mrf::engine
