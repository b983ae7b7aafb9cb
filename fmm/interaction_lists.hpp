#pragma once
// Interaction lists of the FMM, from a dual traversal of the quadtree.
//
// For every target cell T: the source cells S whose multipole expansion is translated
// to T's local expansion (M2L), and, for a leaf T, the source leaves too close for that
// (P2P). With r the cells' point radii and d the distance of their centres, M2L is
// accepted when both series converge at least as fast as theta^p:
//   r_S <= theta (d - r_T)   and   r_T <= theta (d - r_S)
// (the multipole series at the target cell and the local series of the source cell).
// A rule on r_S + r_T alone would let a large cell meet a point-sized one at ratio
// close to its parameter, and such pairs dominate the error in clustered inputs.
// Lists are "gather" lists (each target pulls from its sources), so no two tasks write
// the same cell. Every source-target pair of points is covered exactly once: through one
// M2L on the path from the leaves up, or through one P2P.
#include <cstdint>
#include <mrfluid/fmm/tree.hpp>
#include <vector>

namespace mrf::fmm {

/// Compressed rows: the list of row r is items[offset[r] .. offset[r+1]).
struct CellLists {
  std::vector<std::int64_t> offset;
  std::vector<std::int32_t> items;
  std::size_t size(std::int32_t r) const { return offset[r + 1] - offset[r]; }
  const std::int32_t* begin(std::int32_t r) const { return items.data() + offset[r]; }
  const std::int32_t* end(std::int32_t r) const { return items.data() + offset[r + 1]; }
};

struct InteractionLists {
  CellLists m2l;  ///< per cell (target): source cells, multipole -> local
  CellLists p2p;  ///< per cell (target leaf): source leaves, direct
  double theta = 0;
};

/// The acceptance rule above.
inline bool accepts(double r_src, double r_tgt, double d, double theta) {
  return r_src <= theta * (d - r_tgt) && r_tgt <= theta * (d - r_src);
}
/// The rule for two cells, and no target cell reaching into a source group's zone
/// (Cell::src_reach, tree.hpp): such pairs go down to the leaves' near field.
inline bool accepts(const Cell& S, const Cell& T, double d, double theta) {
  return accepts(S.src_radius, T.tgt_radius, d, theta) && d - T.tgt_radius >= S.src_reach;
}

/// Builds the lists for a convergence ratio 0 < theta < 1 (smaller is more accurate per
/// term and more work). Deterministic and independent of the thread count.
InteractionLists build_interaction_lists(const Quadtree& tree, double theta);

/// Whether every M2L pair of `lists` still passes the acceptance rule with the tree's
/// current radii (after move_points, tree.hpp). If so the lists remain a valid plan: the
/// P2P pairs are exact at any distance and each pair of points is still covered once.
bool lists_still_accepted(const Quadtree& tree, const InteractionLists& lists);

}  // namespace mrf::fmm
