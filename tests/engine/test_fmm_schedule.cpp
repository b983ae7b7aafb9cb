// The FMM task graph checked apart from the physics (TBFMM's counting kernel): the
// passes run through the same graph with a kernel that, instead of expansions, carries
// the set of sources each multipole and local stands for. At the end every
// source-target pair must have been accounted for exactly once, near or far; any task
// run before its inputs were ready shows up as a missing or doubled pair.
#include <doctest/doctest.h>

#include <mrfluid/engine/fmm_graph.hpp>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <mrfluid/fmm/tree.hpp>

#include "point_sets.hpp"

using namespace mrf;

namespace {

struct Range {
  std::int32_t begin = -1, end = -1;  // sources in tree order; -1: not computed yet
};

struct CountingKernel {
  const fmm::Quadtree& tree;
  const fmm::InteractionLists& lists;
  std::vector<Range> multipole;
  std::vector<std::vector<Range>> local, near;
  std::vector<std::vector<std::uint8_t>> hits;  // [target][source], tree order
  std::vector<int> l2p_done;

  CountingKernel(const fmm::Quadtree& t, const fmm::InteractionLists& l) : tree(t), lists(l) {
    reset();
  }

  void reset() {
    multipole.assign(tree.cells.size(), Range{});
    local.assign(tree.cells.size(), {});
    near.assign(tree.cells.size(), {});
    hits.assign(tree.n_tgt(), std::vector<std::uint8_t>(tree.n_src(), 0));
    l2p_done.assign(tree.cells.size(), 0);
  }

  void p2m(std::int32_t c) { multipole[c] = {tree.cells[c].src_begin, tree.cells[c].src_end}; }
  void m2m(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    Range r{cell.src_begin, cell.src_begin};
    for (std::int32_t k = cell.child_begin; k < cell.child_end; ++k) {
      if (multipole[k].begin != r.end) throw std::runtime_error("m2m before its child's multipole");
      r.end = multipole[k].end;
    }
    multipole[c] = r;
  }
  void m2l(std::int32_t c) {
    local[c].clear();
    for (auto s = lists.m2l.begin(c); s != lists.m2l.end(c); ++s) {
      if (multipole[*s].begin < 0) throw std::runtime_error("m2l before the source multipole");
      local[c].push_back(multipole[*s]);
    }
  }
  void l2l(std::int32_t c) {
    const auto& par = local[tree.cells[c].parent];
    local[c].insert(local[c].end(), par.begin(), par.end());
  }
  void p2p(std::int32_t c) {
    near[c].clear();
    for (auto s = lists.p2p.begin(c); s != lists.p2p.end(c); ++s)
      near[c].push_back({tree.cells[*s].src_begin, tree.cells[*s].src_end});
  }
  void l2p(std::int32_t c) {
    const fmm::Cell& cell = tree.cells[c];
    for (std::int32_t t = cell.tgt_begin; t < cell.tgt_end; ++t) {
      for (const auto* set : {&local[c], &near[c]})
        for (const Range& r : *set)
          for (std::int32_t s = r.begin; s < r.end; ++s) ++hits[t][s];
    }
    ++l2p_done[c];
  }
};

void check_exactly_once(const CountingKernel& k) {
  std::size_t bad = 0;
  for (std::size_t t = 0; t < k.hits.size(); ++t)
    for (std::size_t s = 0; s < k.hits[t].size(); ++s) bad += k.hits[t][s] != 1;
  CHECK(bad == 0);
  for (std::size_t c = 0; c < k.tree.cells.size(); ++c) {
    const auto& cell = k.tree.cells[c];
    CHECK(k.l2p_done[c] == ((cell.is_leaf() && cell.n_tgt() > 0) ? 1 : 0));
  }
}

}  // namespace

TEST_CASE("fmm schedule: every pair exactly once, on every distribution and thread count") {
  for (const char* dist : {"uniform", "circles", "clusters", "line", "elongated"}) {
    const auto p = testing::make_points(dist, 1500, 11);
    const fmm::Quadtree tree = fmm::build_quadtree({p.x, p.y}, {}, 12);
    for (double theta : {0.5, 0.7}) {
      const fmm::InteractionLists lists = fmm::build_interaction_lists(tree, theta);
      for (int threads : {1, 2}) {
        for (int cpt : {1, 7, 64}) {
          CAPTURE(dist);
          CAPTURE(theta);
          CAPTURE(threads);
          CAPTURE(cpt);
          CountingKernel k(tree, lists);
          engine::TaskGraph g(std::make_shared<engine::Scheduler>(threads));
          engine::add_fmm_passes(g, tree, lists, engine::make_fmm_groups(tree, cpt), k);
          for (int run = 0; run < 3; ++run) {  // the graph is reused
            k.reset();
            g.run();
            check_exactly_once(k);
          }
        }
      }
    }
  }
}

TEST_CASE("fmm schedule: separate targets") {
  const auto s = testing::make_points("clusters", 1200, 4);
  const auto t = testing::make_points("uniform", 700, 5);
  const fmm::Quadtree tree = fmm::build_quadtree({s.x, s.y}, {t.x, t.y}, 10);
  const fmm::InteractionLists lists = fmm::build_interaction_lists(tree, 0.6);
  CountingKernel k(tree, lists);
  engine::TaskGraph g(std::make_shared<engine::Scheduler>(2));
  engine::add_fmm_passes(g, tree, lists, engine::make_fmm_groups(tree, 5), k);
  g.run();
  check_exactly_once(k);
}
