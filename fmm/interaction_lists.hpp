#pragma once
// Interaction lists of the FMM, from a dual traversal of the quadtree.
//
// For every target cell T: the source cells S whose multipole expansion is translated
// to T's local expansion (M2L), accepted when (r_S + r_T) <= theta |c_S - c_T|, with r
// the cells' point radii; and, for a leaf T, the source leaves too close for that (P2P).
// Lists are "gather" lists (each target pulls from its sources), so no two tasks write
// the same cell. Every source-target pair of points is covered exactly once: through one
// M2L on the path from the leaves up, or through one P2P.
#include <cstdint>
#include <vector>

#include <mrfluid/fmm/tree.hpp>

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

/// Builds the lists for a multipole acceptance parameter 0 < theta < 1 (smaller is more
/// accurate and more work). Deterministic and independent of the thread count.
InteractionLists build_interaction_lists(const Quadtree& tree, double theta);

}  // namespace mrf::fmm
