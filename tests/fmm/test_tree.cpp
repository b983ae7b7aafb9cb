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
        if (cell.level < max_tree_level && t.groups.empty()) {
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
        // A group's points sort by its key point: they may lie outside the square, never
        // outside the radius.
        if (t.groups.empty() || t.group_of[i] < 0) {
          CHECK(std::abs(dx) <= cell.half * (1 + 1e-12));
          CHECK(std::abs(dy) <= cell.half * (1 + 1e-12));
        }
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

TEST_CASE("quadtree: source groups stay whole in one leaf, in order; their zones reach") {
  // Circles of 40-120 points each (leaf size 16, so a group alone overfills a leaf), some
  // nearly touching, among free points.
  std::vector<double> x, y, kx, ky, zone;
  std::vector<std::uint32_t> begin;
  const int sizes[] = {40, 64, 120};
  for (int k = 0; k < 12; ++k) {
    const double cx = 2.04 * (k % 4), cy = 2.5 * (k / 4);
    begin.push_back(std::uint32_t(x.size()));
    kx.push_back(cx), ky.push_back(cy), zone.push_back(1.2 + 0.1 * k);
    const int n = sizes[k % 3];
    for (int j = 0; j < n; ++j)
      x.push_back(cx + std::cos(0.3 + 2 * M_PI * j / n)),
          y.push_back(cy + std::sin(0.3 + 2 * M_PI * j / n));
  }
  begin.push_back(std::uint32_t(x.size()));
  for (int j = 0; j < 300; ++j) x.push_back(-2 + 0.04 * j), y.push_back(-1.5);  // a wall
  const SourceGroups groups{begin, kx, ky, zone};
  const Quadtree t = build_quadtree({x, y}, {}, 16, groups);
  check_tree(t, x.size(), x.size());
  REQUIRE(t.groups.size() == 12);
  for (std::size_t k = 0; k < 12; ++k) {
    const TreeGroup& G = t.groups[k];
    CHECK(G.src_end - G.src_begin == std::int32_t(begin[k + 1] - begin[k]));
    for (std::int32_t i = G.src_begin; i < G.src_end; ++i) {
      CHECK(t.group_of[i] == std::int32_t(k));
      CHECK(t.src_index[i] == std::int32_t(begin[k]) + (i - G.src_begin));  // caller order
    }
  }
  // A leaf of free points alone keeps the size limit.
  for (const Cell& c : t.cells)
    if (c.is_leaf() && std::all_of(t.group_of.begin() + c.src_begin, t.group_of.begin() + c.src_end,
                                   [](std::int32_t g) { return g < 0; }))
      CHECK(c.n_src() <= 16);
  // Every leaf holds whole groups, and reaches as far as their zones.
  for (const Cell& c : t.cells) {
    if (!c.is_leaf()) continue;
    for (std::int32_t i = c.src_begin; i < c.src_end; ++i) {
      const std::int32_t g = t.group_of[i];
      if (g < 0) continue;
      CHECK(t.groups[g].src_begin >= c.src_begin);
      CHECK(t.groups[g].src_end <= c.src_end);
      CHECK(c.src_reach >= std::hypot(kx[g] - c.cx, ky[g] - c.cy) + zone[g] - 1e-12);
    }
  }
  // No accepted M2L reaches into a zone: every target of the target cell is outside
  // every zone of the source cell's groups.
  const auto lists = build_interaction_lists(t, 0.5);
  for (std::size_t c = 0; c < t.cells.size(); ++c)
    for (const std::int32_t* s = lists.m2l.begin(c); s != lists.m2l.end(c); ++s) {
      const Cell &T = t.cells[c], &S = t.cells[*s];
      for (std::int32_t i = S.src_begin; i < S.src_end; ++i) {
        const std::int32_t g = t.group_of[i];
        if (g < 0) continue;
        for (std::int32_t j = T.tgt_begin; j < T.tgt_end; ++j)
          CHECK(std::hypot(t.src_x[j] - kx[g], t.src_y[j] - ky[g]) >= zone[g]);
      }
    }
  // Moving the groups moves their key points and zones.
  std::vector<double> x2 = x, kx2 = kx, zone2 = zone;
  for (auto& v : x2) v += 0.01;
  for (auto& v : kx2) v += 0.01;
  for (auto& v : zone2) v *= 1.5;
  Quadtree m = t;
  move_points(m, {x2, y}, {}, {begin, kx2, ky, zone2});
  CHECK(m.groups[3].x == kx2[3]);
  CHECK(m.groups[3].zone == zone2[3]);
  CHECK_FALSE(lists_still_accepted(m, lists));  // the zones grew by half
  CHECK_THROWS_AS(move_points(m, {x2, y}, {}), std::invalid_argument);
  // Malformed groups are refused.
  std::vector<std::uint32_t> bad = begin;
  bad.back() = std::uint32_t(x.size() + 1);
  CHECK_THROWS_AS(build_quadtree({x, y}, {}, 16, {bad, kx, ky, zone}), std::invalid_argument);
}
