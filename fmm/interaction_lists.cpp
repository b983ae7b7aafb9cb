#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_reduce.h>
#include <oneapi/tbb/scalable_allocator.h>

#include <cmath>
#include <mrfluid/fmm/interaction_lists.hpp>
#include <stdexcept>

namespace mrf::fmm {
namespace {

// Per-cell scratch lists come from TBB's scalable allocator: hundreds of thousands of
// small vectors are filled concurrently, which the system allocator serialises.
using List = std::vector<std::int32_t, tbb::scalable_allocator<std::int32_t>>;

void flatten(const std::vector<List>& rows, CellLists& out) {
  out.offset.assign(rows.size() + 1, 0);
  for (std::size_t r = 0; r < rows.size(); ++r)
    out.offset[r + 1] = out.offset[r] + static_cast<std::int64_t>(rows[r].size());
  out.items.resize(out.offset.back());
  tbb::parallel_for(std::size_t{0}, rows.size(), [&](std::size_t r) {
    std::copy(rows[r].begin(), rows[r].end(), out.items.begin() + out.offset[r]);
  });
}

}  // namespace

InteractionLists build_interaction_lists(const Quadtree& tree, double theta) {
  if (!(theta > 0 && theta < 1)) throw std::invalid_argument("fmm: theta must be in (0, 1)");
  const std::size_t n = tree.cells.size();
  std::vector<List> m2l(n), p2p(n), deferred(n);

  // Top-down over target cells; a cell's candidates are the sources its parent could
  // neither accept nor settle (its "deferred" list). The root starts from the root.
  for (int level = 0; level < tree.levels(); ++level) {
    tbb::parallel_for(
        tbb::blocked_range<std::int32_t>(tree.level_begin[level], tree.level_begin[level + 1], 16),
        [&](const auto& r) {
          List queue;
          for (std::int32_t t = r.begin(); t < r.end(); ++t) {
            const Cell& T = tree.cells[t];
            if (T.n_tgt() == 0) continue;
            queue.clear();
            if (T.parent < 0)
              queue.push_back(0);
            else
              queue.assign(deferred[T.parent].rbegin(), deferred[T.parent].rend());
            while (!queue.empty()) {
              const std::int32_t s = queue.back();
              queue.pop_back();
              const Cell& S = tree.cells[s];
              if (S.n_src() == 0) continue;
              const double dx = S.cx - T.cx, dy = S.cy - T.cy;
              const double d = std::sqrt(dx * dx + dy * dy);
              if (accepts(S, T, d, theta)) {
                m2l[t].push_back(s);
              } else if (T.is_leaf() && S.is_leaf()) {
                p2p[t].push_back(s);
              } else if (S.is_leaf() || (!T.is_leaf() && T.half >= S.half)) {
                deferred[t].push_back(s);  // settled by T's children
              } else {
                // Split the source; reversed so that children are visited in Morton order.
                for (std::int32_t k = S.child_end - 1; k >= S.child_begin; --k) queue.push_back(k);
              }
            }
          }
        });
    // The parents' deferred lists are no longer needed.
    if (level > 0)
      for (std::int32_t c = tree.level_begin[level - 1]; c < tree.level_begin[level]; ++c)
        List().swap(deferred[c]);
  }
  InteractionLists lists;
  lists.theta = theta;
  flatten(m2l, lists.m2l);
  flatten(p2p, lists.p2p);
  return lists;
}

bool lists_still_accepted(const Quadtree& tree, const InteractionLists& lists) {
  const auto n = static_cast<std::int32_t>(tree.cells.size());
  if (lists.m2l.offset.size() != std::size_t(n) + 1) return false;
  return tbb::parallel_reduce(
      tbb::blocked_range<std::int32_t>(0, n, 256), true,
      [&](const tbb::blocked_range<std::int32_t>& r, bool ok) {
        for (std::int32_t t = r.begin(); ok && t < r.end(); ++t) {
          const Cell& T = tree.cells[t];
          for (const std::int32_t* s = lists.m2l.begin(t); ok && s != lists.m2l.end(t); ++s) {
            const Cell& S = tree.cells[*s];
            const double dx = S.cx - T.cx, dy = S.cy - T.cy;
            ok = accepts(S, T, std::sqrt(dx * dx + dy * dy), lists.theta);
          }
        }
        return ok;
      },
      [](bool a, bool b) { return a && b; });
}

}  // namespace mrf::fmm
