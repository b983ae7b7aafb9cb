#include <mrfluid/bem/disjoint_sets.hpp>
#include <numeric>
#include <utility>

namespace mrf::bem {

DisjointSets::DisjointSets(std::size_t n) : parent_(n), size_(n, 1) {
  std::iota(parent_.begin(), parent_.end(), std::size_t{0});
}

std::size_t DisjointSets::find(std::size_t i) {
  while (parent_[i] != i) i = parent_[i] = parent_[parent_[i]];
  return i;
}

std::size_t DisjointSets::join(std::size_t a, std::size_t b) {
  a = find(a), b = find(b);
  if (a == b) return a;
  if (size_[a] < size_[b]) std::swap(a, b);
  parent_[b] = a, size_[a] += size_[b];
  return a;
}

}  // namespace mrf::bem
