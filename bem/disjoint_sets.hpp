#pragma once
// Disjoint sets over 0..n-1 (union-find with path halving and union by size): the
// clusters of particles that touch or nearly touch. The preconditioner's blocks, the
// contact programme's connected components and the chain statistics are all such
// clusters, grouped by this one structure.
#include <cstddef>
#include <vector>

namespace mrf::bem {

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n);

  /// The representative of i's set.
  std::size_t find(std::size_t i);
  /// Joins the sets of a and b and returns the union's representative: the larger set's,
  /// a's on a tie, so that the representatives do not depend on anything but the order
  /// of the joins.
  std::size_t join(std::size_t a, std::size_t b);
  /// How many elements i's set holds.
  std::size_t size_of(std::size_t i) { return size_[find(i)]; }

 private:
  std::vector<std::size_t> parent_, size_;
};

}  // namespace mrf::bem
