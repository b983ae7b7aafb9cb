#pragma once
// Adaptive quadtree over source and target points.
//
// Cells are stored level by level, each level in Morton (Z) order, so that a group of
// cells is a contiguous index range and a cell's children are contiguous at the next
// level. A cell is split while it holds more than `leaf_size` sources or targets; only
// non-empty children exist, so the tree adapts to clusters, circles, lines and
// elongated boxes. Points are sorted by Morton key; the permutations map tree order
// back to the caller's order.
//
//   mrf::fmm::Quadtree tree = mrf::fmm::build_quadtree(sources, targets, 40);
//   // tree.cells[c].src_begin .. src_end index tree.src_x / tree.src_y
#include <cstdint>
#include <mrfluid/fmm/types.hpp>
#include <vector>

namespace mrf::fmm {

struct Cell {
  double cx = 0, cy = 0;  ///< geometric centre (expansion centre)
  double half = 0;        ///< half the side of the square cell
  double src_radius = 0;  ///< bound on |w - centre| over the cell's sources
  double tgt_radius = 0;  ///< bound on |z - centre| over the cell's targets
  /// Targets closer to the centre than this may lie in a source group's zone, where the
  /// group's point multipole is not its field (SourceGroups); 0 without groups.
  double src_reach = 0;
  std::int32_t level = 0;
  std::int32_t parent = -1;
  std::int32_t child_begin = 0, child_end = 0;  ///< children (contiguous), empty for a leaf
  std::int32_t src_begin = 0, src_end = 0;      ///< sources in tree order
  std::int32_t tgt_begin = 0, tgt_end = 0;      ///< targets in tree order
  bool is_leaf() const { return child_begin == child_end; }
  std::int32_t n_src() const { return src_end - src_begin; }
  std::int32_t n_tgt() const { return tgt_end - tgt_begin; }
};

/// Sources that belong together: group g is the caller's sources [begin[g], begin[g+1]),
/// sorted by its key point (x[g], y[g]) so that the tree keeps them in one leaf, next to
/// one another and in the caller's order. zone[g] is the distance from the key point
/// within which the group's sources taken as points are not accurate enough as its
/// field (a circle's nodes sampling a density: the FMM evaluates such a group there by
/// its own series, FmmEvaluator), so that no M2L takes the group's cell for a target
/// cell that reaches into it (Cell::src_reach). Sources in no group are free points.
struct SourceGroups {
  std::span<const std::uint32_t> begin;  ///< groups + 1 offsets, ascending; empty: none
  std::span<const double> x, y, zone;    ///< per group
  std::size_t size() const { return begin.empty() ? 0 : begin.size() - 1; }
};

/// A group in tree order (Quadtree::groups).
struct TreeGroup {
  std::int32_t src_begin = 0, src_end = 0;  ///< its sources in tree order
  double x = 0, y = 0, zone = 0;            ///< key point (centre) and zone
};

struct Quadtree {
  std::vector<Cell> cells;                ///< level by level, Morton order in a level
  std::vector<std::int32_t> level_begin;  ///< cells of level l: [level_begin[l], level_begin[l+1])
  std::vector<double> src_x, src_y;       ///< sources in tree order
  std::vector<double> tgt_x, tgt_y;       ///< targets in tree order (empty when self)
  std::vector<std::int32_t> src_index;    ///< tree order -> caller's source index
  std::vector<std::int32_t> tgt_index;    ///< tree order -> caller's target index
  bool self = true;                       ///< targets are the sources themselves
  std::vector<TreeGroup> groups;          ///< source groups, in tree order
  std::vector<std::int32_t>
      group_of;  ///< tree order -> its group, -1: a free point (empty: no groups)
  int leaf_size = 0;

  int levels() const { return static_cast<int>(level_begin.size()) - 1; }
  std::size_t n_src() const { return src_x.size(); }
  std::size_t n_tgt() const { return self ? src_x.size() : tgt_x.size(); }
  const std::vector<double>& target_x() const { return self ? src_x : tgt_x; }
  const std::vector<double>& target_y() const { return self ? src_y : tgt_y; }
};

/// Deepest level: keys hold 31 bits per coordinate. Points closer than
/// (box side) / 2^31 share a leaf, which may then exceed leaf_size.
inline constexpr int max_tree_level = 31;

/// Builds the tree. `targets` empty means the targets are the sources (self-interaction).
/// With source groups (self-interaction only) a group never spans two leaves: a cell
/// whose sources all share one key point is a leaf, whatever its size.
/// Throws std::invalid_argument naming the first non-finite coordinate or a malformed
/// group. Runs in parallel on the calling task arena; the result does not depend on the
/// number of threads.
Quadtree build_quadtree(PointsView sources, PointsView targets, int leaf_size,
                        const SourceGroups& groups = {});

/// Moves the tree's points to new coordinates (the same points, in the caller's order
/// of build_quadtree) and recomputes the cells' radii; the cells, their centres and
/// which points they hold stay. How a time stepper updates the tree of a configuration
/// whose points moved little instead of building it anew. A point may leave its cell's
/// square: the radii still bound it, so the expansions stay valid, but lists built for
/// the old radii must be checked again (lists_still_accepted, interaction_lists.hpp).
/// The groups' key points and zones move too (the same groups, or none if the tree has
/// none). Throws std::invalid_argument on other counts or a non-finite coordinate.
void move_points(Quadtree& tree, PointsView sources, PointsView targets,
                 const SourceGroups& groups = {});

}  // namespace mrf::fmm
