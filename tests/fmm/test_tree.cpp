// Quadtree invariants on every distribution: each point in exactly one leaf, inside its
// cell, leaves within the size limit, children contiguous, radii bounding the points.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <mrfluid/fmm/tree.hpp>
#include <numeric>

#include "point_sets.hpp"

using namespace mrf::fmm;

namespace {

void check_tree(const Quadtree& t, std::size_t ns, std::size_t nt) {
  REQUIRE(t.n_src() == ns);
  REQUIRE(t.n_tgt() == nt);
  // Permutations are permutations.
  std::vector<std::int32_t> idx = t.src_index;
  std::sort(idx.begin(), idx.end());
  for (std::size_t i = 0; i < ns; ++i) REQUIRE(idx[i] == static_cast<std::int32_t>(i));
  std::size_t src_in_leaves = 0, tgt_in_leaves = 0;
  for (int l = 0; l < t.levels(); ++l) {
    for (std::int32_t c = t.level_begin[l]; c < t.level_begin[l + 1]; ++c) {
      const Cell& cell = t.cells[c];
      REQUIRE(cell.level == l);
      if (c > 0) REQUIRE(cell.parent >= 0);
      if (cell.is_leaf()) {
        src_in_leaves += cell.n_src();
        tgt_in_leaves += cell.n_tgt();
        if (cell.level < max_tree_level) {
          CHECK(cell.n_src() <= t.leaf_size);
          CHECK(cell.n_tgt() <= t.leaf_size);
        }
      } else {
        // Children tile the parent's ranges in order.
        REQUIRE(t.cells[cell.child_begin].src_begin == cell.src_begin);
        REQUIRE(t.cells[cell.child_end - 1].src_end == cell.src_end);
        for (std::int32_t k = cell.child_begin; k < cell.child_end; ++k) {
          REQUIRE(t.cells[k].parent == c);
          REQUIRE(t.cells[k].n_src() + t.cells[k].n_tgt() > 0);
          if (k > cell.child_begin) REQUIRE(t.cells[k].src_begin == t.cells[k - 1].src_end);
        }
      }
      for (std::int32_t i = cell.src_begin; i < cell.src_end; ++i) {
        const double dx = t.src_x[i] - cell.cx, dy = t.src_y[i] - cell.cy;
        CHECK(std::abs(dx) <= cell.half * (1 + 1e-12));
        CHECK(std::abs(dy) <= cell.half * (1 + 1e-12));
        CHECK(std::hypot(dx, dy) <= cell.src_radius * (1 + 1e-12) + 1e-300);
      }
    }
  }
  CHECK(src_in_leaves == ns);
  CHECK(tgt_in_leaves == nt);
}

}  // namespace

TEST_CASE("quadtree: invariants on every distribution") {
  for (const char* dist : {"uniform", "circles", "clusters", "line", "elongated"}) {
    CAPTURE(dist);
    const auto p = mrf::testing::make_points(dist, 5000, 3);
    const Quadtree t = build_quadtree({p.x, p.y}, {}, 30);
    check_tree(t, p.size(), p.size());
    // Sorted coordinates are the input's, permuted.
    for (std::size_t i = 0; i < p.size(); ++i) {
      REQUIRE(t.src_x[i] == p.x[t.src_index[i]]);
      REQUIRE(t.src_y[i] == p.y[t.src_index[i]]);
    }
  }
}

TEST_CASE("quadtree: separate targets outside the sources' box") {
  const auto s = mrf::testing::make_points("uniform", 3000, 1);
  auto t = mrf::testing::make_points("clusters", 2000, 2);
  for (auto& x : t.x) x = 3 * x - 1;  // spills outside [0, 1]
  const Quadtree tree = build_quadtree({s.x, s.y}, {t.x, t.y}, 25);
  CHECK_FALSE(tree.self);
  check_tree(tree, s.size(), t.size());
}

TEST_CASE("quadtree: coincident points stop at the deepest level") {
  std::vector<double> x(100, 0.25), y(100, -3.0);
  x.push_back(1.0);
  y.push_back(1.0);
  const Quadtree t = build_quadtree({x, y}, {}, 8);
  check_tree(t, x.size(), x.size());
  CHECK(t.levels() == max_tree_level + 1);
}

TEST_CASE("quadtree: non-finite coordinates are rejected with the index") {
  std::vector<double> x = {0, 1, NAN, 3}, y = {0, 1, 2, 3};
  CHECK_THROWS_WITH_AS(build_quadtree({x, y}, {}, 4), doctest::Contains("source point 2"),
                       std::invalid_argument);
  std::vector<double> tx = {0, INFINITY}, ty = {0, 0};
  x[2] = 2;
  CHECK_THROWS_WITH_AS(build_quadtree({x, y}, {tx, ty}, 4), doctest::Contains("target point 1"),
                       std::invalid_argument);
}

TEST_CASE("interaction lists: accepted pairs satisfy the acceptance rule") {
  const auto p = mrf::testing::make_points("clusters", 4000, 5);
  const Quadtree t = build_quadtree({p.x, p.y}, {}, 20);
  for (double theta : {0.4, 0.6, 0.8}) {
    const InteractionLists L = build_interaction_lists(t, theta);
    for (std::int32_t c = 0; c < static_cast<std::int32_t>(t.cells.size()); ++c) {
      const Cell& T = t.cells[c];
      for (auto s = L.m2l.begin(c); s != L.m2l.end(c); ++s) {
        const Cell& S = t.cells[*s];
        const double d = std::hypot(S.cx - T.cx, S.cy - T.cy);
        REQUIRE(S.src_radius <= theta * (d - T.tgt_radius));
        REQUIRE(T.tgt_radius <= theta * (d - S.src_radius));
      }
      if (!T.is_leaf()) REQUIRE(L.p2p.size(c) == 0);
      for (auto s = L.p2p.begin(c); s != L.p2p.end(c); ++s) REQUIRE(t.cells[*s].is_leaf());
    }
  }
  CHECK_THROWS_AS(build_interaction_lists(t, 1.0), std::invalid_argument);
}

TEST_CASE("quadtree: moved points keep their cells, and radii that bound them") {
  const auto p = mrf::testing::make_points("circles", 4000, 8);
  Quadtree t = build_quadtree({p.x, p.y}, {}, 30);
  const Quadtree built = t;
  const InteractionLists L = build_interaction_lists(t, 0.5);
  // To the same points: the same radii, bit for bit, and the lists stand.
  move_points(t, {p.x, p.y}, {});
  for (std::size_t c = 0; c < t.cells.size(); ++c) {
    REQUIRE(t.cells[c].src_radius == built.cells[c].src_radius);
    REQUIRE(t.cells[c].tgt_radius == built.cells[c].tgt_radius);
  }
  CHECK(lists_still_accepted(t, L));
  // Far: every point to the place of another. The cells stay (same ranges), their
  // radii grow to bound points outside their squares, and the old lists fail the rule.
  auto q = p;
  std::reverse(q.x.begin(), q.x.end());
  std::reverse(q.y.begin(), q.y.end());
  move_points(t, {q.x, q.y}, {});
  bool outside = false;
  for (std::size_t c = 0; c < t.cells.size(); ++c) {
    const Cell& cell = t.cells[c];
    REQUIRE(cell.src_begin == built.cells[c].src_begin);
    REQUIRE(cell.src_end == built.cells[c].src_end);
    for (std::int32_t i = cell.src_begin; i < cell.src_end; ++i) {
      REQUIRE(t.src_x[i] == q.x[t.src_index[i]]);
      const double dx = t.src_x[i] - cell.cx, dy = t.src_y[i] - cell.cy;
      REQUIRE(std::hypot(dx, dy) <= cell.src_radius * (1 + 1e-12));
      outside = outside || std::abs(dx) > cell.half || std::abs(dy) > cell.half;
    }
  }
  CHECK(outside);
  CHECK_FALSE(lists_still_accepted(t, L));
  CHECK_THROWS_AS(move_points(t, {std::span(q.x).first(10), std::span(q.y).first(10)}, {}),
                  std::invalid_argument);
}
