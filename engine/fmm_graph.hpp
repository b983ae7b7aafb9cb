#pragma once
// The FMM passes as tasks of a TaskGraph, built in one place from a table of passes.
//
// Cells are grouped (a contiguous run of cells of one level, `cells_per_task` long) and
// each pass becomes one task per group. The table names, per pass, the cells it
// applies to, the blocks it reads and writes and its priority; the TaskGraph derives
// the edges, so P2P starts at once and overlaps the upward pass and M2L, and each
// group waits only for the groups it really reads. M2L and P2P are gathers: a task
// writes only its own group's locals or near field.
//
// The arithmetic is the Kernel's (TBFMM style), a type with one method per pass that
// works on a single cell:
//   p2m(c)  leaf c: its sources -> multipole(c)             (assigns)
//   m2m(c)  inner c: its children's multipoles -> multipole(c) (assigns)
//   m2l(c)  local(c) = sum of M2L over lists.m2l of c        (assigns)
//   l2l(c)  local(c) += L2L of local(parent(c))
//   p2p(c)  leaf c: near(c) = sum of P2P over lists.p2p of c (assigns)
//   l2p(c)  leaf c: result at its targets = near(c) + L2P of local(c)
// The FMM evaluator plugs in the Laplace kernel; tests plug in one that only counts.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <mrfluid/engine/task_graph.hpp>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <mrfluid/fmm/tree.hpp>
#include <string>
#include <vector>

namespace mrf::engine {

struct FmmGroup {
  int level = 0;
  std::int32_t begin = 0, end = 0;  ///< cells
  int index_in_level = 0;
};

struct FmmGroups {
  std::vector<FmmGroup> groups;
  std::vector<std::int32_t> group_of;  ///< cell -> group
};

/// Cuts every level into runs of `cells_per_task` cells.
inline FmmGroups make_fmm_groups(const fmm::Quadtree& tree, int cells_per_task) {
  FmmGroups G;
  G.group_of.assign(tree.cells.size(), 0);
  cells_per_task = std::max(1, cells_per_task);
  for (int l = 0; l < tree.levels(); ++l) {
    int k = 0;
    for (std::int32_t b = tree.level_begin[l]; b < tree.level_begin[l + 1]; b += cells_per_task) {
      const std::int32_t e = std::min(b + cells_per_task, tree.level_begin[l + 1]);
      for (std::int32_t c = b; c < e; ++c)
        G.group_of[c] = static_cast<std::int32_t>(G.groups.size());
      G.groups.push_back({l, b, e, k++});
    }
  }
  return G;
}

/// The block kinds of the FMM passes; other work in the same graph (boundary-element
/// corrections, force integration, output) declares accesses to these to run after
/// or alongside the evaluation.
struct FmmBlocks {
  explicit FmmBlocks(TaskGraph& g)
      : multipole_kind(g.block("multipole", 0).kind),
        local_kind(g.block("local", 0).kind),
        near_kind(g.block("near", 0).kind),
        output_kind(g.block("output", 0).kind),
        series_kind(g.block("series", 0).kind) {}
  std::uint32_t multipole_kind, local_kind, near_kind, output_kind, series_kind;
  Block multipole(std::int32_t group) const { return {multipole_kind, std::uint64_t(group)}; }
  Block local(std::int32_t group) const { return {local_kind, std::uint64_t(group)}; }
  Block near(std::int32_t group) const { return {near_kind, std::uint64_t(group)}; }
  Block output(std::int32_t group) const { return {output_kind, std::uint64_t(group)}; }
  /// The own series of the circles in a group's leaves (a tree with source groups).
  Block series(std::int32_t group) const { return {series_kind, std::uint64_t(group)}; }
};

/// Adds the tasks of one FMM evaluation to `graph`. `kernel` must outlive the graph.
template <class Kernel>
void add_fmm_passes(TaskGraph& graph, const fmm::Quadtree& tree, const fmm::InteractionLists& lists,
                    const FmmGroups& groups, Kernel& kernel) {
  using Blocks = std::vector<Block>;
  const FmmBlocks B(graph);
  const auto& cells = tree.cells;

  // Which cells each pass works on.
  using Applies = bool (*)(const fmm::Cell&);
  const Applies leaf = [](const fmm::Cell& c) { return c.is_leaf(); };
  const Applies inner = [](const fmm::Cell& c) { return !c.is_leaf(); };
  const Applies target = [](const fmm::Cell& c) { return c.n_tgt() > 0; };
  const Applies child_target = [](const fmm::Cell& c) { return c.n_tgt() > 0 && c.parent >= 0; };
  const Applies leaf_target = [](const fmm::Cell& c) { return c.is_leaf() && c.n_tgt() > 0; };

  // What each pass reads, per group, each block once (a stamp per group, no sort).
  std::vector<std::int32_t> stamp(groups.groups.size(), -1);
  std::int32_t current = 0;
  auto once = [&](std::int32_t g) {
    if (stamp[g] == current) return false;
    stamp[g] = current;
    return true;
  };
  auto child_multipoles = [&](const FmmGroup& g) {
    Blocks out;
    for (std::int32_t c = g.begin; c < g.end; ++c)
      if (!cells[c].is_leaf())
        for (std::int32_t k = groups.group_of[cells[c].child_begin];
             k <= groups.group_of[cells[c].child_end - 1]; ++k)
          if (once(k)) out.push_back(B.multipole(k));
    return out;
  };
  auto source_multipoles = [&](const FmmGroup& g) {
    Blocks out;
    for (std::int32_t c = g.begin; c < g.end; ++c)
      for (const std::int32_t* s = lists.m2l.begin(c); s != lists.m2l.end(c); ++s)
        if (once(groups.group_of[*s])) out.push_back(B.multipole(groups.group_of[*s]));
    return out;
  };
  // A tree with source groups (circles, FmmEvaluator): P2M also writes each circle's
  // series, which the near field of the leaves around it reads.
  const bool series = !tree.groups.empty();
  auto near_series = [&](const FmmGroup& g) {
    Blocks out;
    if (!series) return out;
    for (std::int32_t c = g.begin; c < g.end; ++c)
      for (const std::int32_t* s = lists.p2p.begin(c); s != lists.p2p.end(c); ++s)
        if (once(groups.group_of[*s])) out.push_back(B.series(groups.group_of[*s]));
    return out;
  };
  auto parent_locals = [&](const FmmGroup& g) {
    Blocks out;
    for (std::int32_t c = g.begin; c < g.end; ++c)
      if (cells[c].parent >= 0 && once(groups.group_of[cells[c].parent]))
        out.push_back(B.local(groups.group_of[cells[c].parent]));
    return out;
  };

  using Body = void (Kernel::*)(std::int32_t);
  struct PassRow {
    const char* name;
    int priority;  // the upward pass and M2L are the critical path; P2P is filler
    Applies applies;
    std::function<Blocks(const FmmGroup&, std::int32_t)> reads, writes;
    Body body;
    bool bottom_up;  // levels from the leaves up
  };
  auto none = [](const FmmGroup&, std::int32_t) { return Blocks{}; };
  // clang-format off
  const PassRow table[] = {
    {"p2m", 3, leaf,         none,
        [&](const FmmGroup&, std::int32_t g) {
          return series ? Blocks{B.multipole(g), B.series(g)} : Blocks{B.multipole(g)}; },
        &Kernel::p2m, true},
    {"m2m", 3, inner,        [&](const FmmGroup& g, std::int32_t) { return child_multipoles(g); },
        [&](const FmmGroup&, std::int32_t g) { return Blocks{B.multipole(g)}; }, &Kernel::m2m, true},
    {"m2l", 2, target,       [&](const FmmGroup& g, std::int32_t) { return source_multipoles(g); },
        [&](const FmmGroup&, std::int32_t g) { return Blocks{B.local(g)}; },     &Kernel::m2l, false},
    {"l2l", 1, child_target, [&](const FmmGroup& g, std::int32_t) { return parent_locals(g); },
        [&](const FmmGroup&, std::int32_t g) { return Blocks{B.local(g)}; },     &Kernel::l2l, false},
    {"p2p", 0, leaf_target,  [&](const FmmGroup& g, std::int32_t) { return near_series(g); },
        [&](const FmmGroup&, std::int32_t g) { return Blocks{B.near(g)}; },      &Kernel::p2p, false},
    {"l2p", 1, leaf_target,  [&](const FmmGroup&, std::int32_t g) { return Blocks{B.local(g), B.near(g)}; },
        [&](const FmmGroup&, std::int32_t g) { return Blocks{B.near(g), B.output(g)}; }, &Kernel::l2p, false},
  };
  // clang-format on

  // Program order: pass by pass in table order, level by level within a pass (the
  // upward passes from the deepest level). Any order that is correct sequentially is
  // correct in parallel; the TaskGraph keeps only the edges the accesses require.
  std::vector<std::vector<std::int32_t>> by_level(tree.levels());
  for (std::int32_t gi = 0; gi < static_cast<std::int32_t>(groups.groups.size()); ++gi)
    by_level[groups.groups[gi].level].push_back(gi);
  for (const PassRow& row : table) {
    for (int li = 0; li < tree.levels(); ++li) {
      const int level = row.bottom_up ? tree.levels() - 1 - li : li;
      for (std::int32_t gi : by_level[level]) {
        const FmmGroup& g = groups.groups[gi];
        std::vector<std::int32_t> work;
        for (std::int32_t c = g.begin; c < g.end; ++c)
          if (row.applies(cells[c])) work.push_back(c);
        if (work.empty()) continue;
        ++current;
        const Blocks reads = row.reads(g, gi);
        graph.add(std::string(row.name) + " l" + std::to_string(level) + " g" +
                      std::to_string(g.index_in_level),
                  row.name, row.priority, reads, row.writes(g, gi),
                  [&kernel, body = row.body, work = std::move(work)] {
                    for (std::int32_t c : work) (kernel.*body)(c);
                  });
      }
    }
  }
}

}  // namespace mrf::engine
